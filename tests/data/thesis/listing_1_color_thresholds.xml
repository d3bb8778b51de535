<?xml version="1.0" encoding="UTF-8"?>
<color_thresholds>
  <color name="blue">
    <thresholds count="2">
      <threshold_1 type="lower">
        <hue>107.0</hue>
        <saturation>200.0</saturation>
        <value>50.0</value>
      </threshold_1>
      <threshold_2 type="upper">
        <hue>118.0</hue>
        <saturation>256.0</saturation>
        <value>256.0</value>
      </threshold_2>
    </thresholds>
  </color>
  <color name="red">
    <thresholds count="4">
      <threshold_1 type="lower">
        <hue>173.0</hue>
        <saturation>118.0</saturation>
        <value>85.0</value>
      </threshold_1>
      <threshold_2 type="upper">
        <hue>180.0</hue>
        <saturation>256.0</saturation>
        <value>256.0</value>
      </threshold_2>
        <threshold_3 type="lower">
            <hue>0.0</hue>
            <saturation>118.0</saturation>
            <value>85.0</value>
        </threshold_3>
        <threshold_4 type="upper">
            <hue>8.0</hue>
            <saturation>256.0</saturation>
            <value>256.0</value>
        </threshold_4>
    </thresholds>
  </color>
</color_thresholds>
