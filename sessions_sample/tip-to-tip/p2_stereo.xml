<?xml version="1.0" encoding="UTF-8"?>
<opencv_storage>
<image_width>640</image_width>
<image_height>480</image_height>
<K_left type_id="opencv-matrix">
  <rows>3</rows>
  <cols>3</cols>
  <dt>d</dt>
  <data>
    542.04782 0. 314.79313000000002 0. 547.44178999999997 237.9066 0. 0.
    1.</data></K_left>
<D_left type_id="opencv-matrix">
  <rows>1</rows>
  <cols>5</cols>
  <dt>d</dt>
  <data>
    -0.11092 0.15687000000000001 -0.00248 -0.00181 0.</data></D_left>
<K_right type_id="opencv-matrix">
  <rows>3</rows>
  <cols>3</cols>
  <dt>d</dt>
  <data>
    543.95326 0. 329.75157000000002 0. 547.90733 229.84456 0. 0. 1.</data></K_right>
<D_right type_id="opencv-matrix">
  <rows>1</rows>
  <cols>5</cols>
  <dt>d</dt>
  <data>
    -0.11636000000000001 0.16045999999999999 -0.00014999999999999999
    -0.0047400000000000003 0.</data></D_right>
<R type_id="opencv-matrix">
  <rows>3</rows>
  <cols>3</cols>
  <dt>d</dt>
  <data>
    0.87451601517978372 0.0058688188005052832 0.48496112850408851
    0.0051984088881604287 0.99975591770057526 -0.021472809963116415
    -0.48496877810752287 0.021299342444485295 0.87427205278009934</data></R>
<T type_id="opencv-matrix">
  <rows>3</rows>
  <cols>1</cols>
  <dt>d</dt>
  <data>
    -320.54696000000001 -1.9222300000000001 85.597149999999999</data></T>
</opencv_storage>
