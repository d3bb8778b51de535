<?xml version="1.0" encoding="UTF-8"?>
<session format="handle-session" version="1">
  <name>finger-flex</name>
  <created>2025-12-13T10:00:00.000000+00:00</created>
  <description>Sample session: synthetic finger-flex motion, 60 frame sets at 60 fps (regenerate with scripts/make-sample-data)</description>
  <cameras count="3">
    <camera id="1" position="left" folder="cam_1" data="cam_1/data.xml">
      <device>synthetic</device>
      <width>640</width>
      <height>480</height>
      <pixel_format>YUYV</pixel_format>
      <fps>60</fps>
    </camera>
    <camera id="2" position="middle" folder="cam_2" data="cam_2/data.xml">
      <device>synthetic</device>
      <width>640</width>
      <height>480</height>
      <pixel_format>YUYV</pixel_format>
      <fps>60</fps>
    </camera>
    <camera id="3" position="right" folder="cam_3" data="cam_3/data.xml">
      <device>synthetic</device>
      <width>640</width>
      <height>480</height>
      <pixel_format>YUYV</pixel_format>
      <fps>60</fps>
    </camera>
  </cameras>
  <calibration file="calibration.xml"/>
</session>
