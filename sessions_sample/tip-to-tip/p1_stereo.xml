<?xml version="1.0" encoding="UTF-8"?>
<opencv_storage>
<image_width>640</image_width>
<image_height>480</image_height>
<K_left type_id="opencv-matrix">
  <rows>3</rows>
  <cols>3</cols>
  <dt>d</dt>
  <data>
    539.59297000000004 0. 289.59645999999998 0. 544.48877000000005
    259.95388000000003 0. 0. 1.</data></K_left>
<D_left type_id="opencv-matrix">
  <rows>1</rows>
  <cols>5</cols>
  <dt>d</dt>
  <data>
    -0.10789 0.15179000000000001 -0.00109 -0.00116 0.</data></D_left>
<K_right type_id="opencv-matrix">
  <rows>3</rows>
  <cols>3</cols>
  <dt>d</dt>
  <data>
    542.04782 0. 314.79313000000002 0. 547.44178999999997 237.9066 0. 0.
    1.</data></K_right>
<D_right type_id="opencv-matrix">
  <rows>1</rows>
  <cols>5</cols>
  <dt>d</dt>
  <data>
    -0.11092 0.15687000000000001 -0.00248 -0.00181 0.</data></D_right>
<R type_id="opencv-matrix">
  <rows>3</rows>
  <cols>3</cols>
  <dt>d</dt>
  <data>
    0.87815551600349517 -0.0021242107568479641 0.47837054407780544
    0.016171753975514319 0.99955039693142611 -0.025248333956598104
    -0.47810183443068965 0.029908054481844172 0.87779504680256681</data></R>
<T type_id="opencv-matrix">
  <rows>3</rows>
  <cols>1</cols>
  <dt>d</dt>
  <data>
    -321.18155999999999 -3.65293 80.170389999999998</data></T>
</opencv_storage>
