"""The processing pipeline: from a session's images to output/NNNNNN.xml per frame set.

Stages (thesis 5.2.6, figure 5.12): images (decode, segment, moments), stereo
(rectify centroids, correspond, triangulate, merge), hand (assign, joint centres,
DH). :func:`process_session` runs them over a whole session: the image stage in
parallel worker processes, the stateful stereo and hand stages in frame order.
"""
