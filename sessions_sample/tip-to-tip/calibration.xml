<?xml version="1.0" encoding="UTF-8"?>
<calibration>
  <hand_dimensions file="hand_dimensions.xml"/>
  <color_thresholds file="color_thresholds.xml"/>
  <reference_camera>2</reference_camera>
  <stereo_pair id="1" left_camera="1" right_camera="2" file="p1_stereo.xml"/>
  <stereo_pair id="2" left_camera="2" right_camera="3" file="p2_stereo.xml"/>
  <merge_thresholds>
    <x>6.0</x>
    <y>3.0</y>
    <z>7.0</z>
  </merge_thresholds>
</calibration>
