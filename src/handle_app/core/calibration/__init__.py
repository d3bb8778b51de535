"""Calibration inside the tool, checked before anything is written.

- :mod:`.checkerboard`: the board, image folders, corner detection;
- :mod:`.camera`: one camera's intrinsics (Zhang) and the lens-model check;
- :mod:`.corner_order`: agreeing corner order between the images of a stereo view;
- :mod:`.stereo_pair`: one pair (``calibrate-pair``); :mod:`.rig`: both pairs
  (``calibrate-rig``), with :mod:`.multiview` for the three-camera refinement;
- :mod:`.report`: the text reports;
- :mod:`.thresholds`: colour thresholds from sample plates (``calibrate-thresholds``);
- :mod:`.rod`, :mod:`.rod_plot`, :mod:`.rod_session`: the 100 mm test object
  (``evaluate-rod``).
"""
