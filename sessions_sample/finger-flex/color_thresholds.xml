<?xml version="1.0" encoding="UTF-8"?>
<color_thresholds>
  <color name="yellow" finger="thumb" wrist="1">
    <thresholds count="2">
      <threshold_1 type="lower">
        <hue>25.0</hue>
        <saturation>116.0</saturation>
        <value>112.0</value>
      </threshold_1>
      <threshold_2 type="upper">
        <hue>36.0</hue>
        <saturation>256.0</saturation>
        <value>256.0</value>
      </threshold_2>
    </thresholds>
  </color>
  <color name="blue" finger="index">
    <thresholds count="2">
      <threshold_1 type="lower">
        <hue>107.0</hue>
        <saturation>116.0</saturation>
        <value>116.0</value>
      </threshold_1>
      <threshold_2 type="upper">
        <hue>118.0</hue>
        <saturation>256.0</saturation>
        <value>256.0</value>
      </threshold_2>
    </thresholds>
  </color>
  <color name="red" finger="middle">
    <thresholds count="4">
      <threshold_1 type="lower">
        <hue>169.0</hue>
        <saturation>124.0</saturation>
        <value>116.0</value>
      </threshold_1>
      <threshold_2 type="upper">
        <hue>180.0</hue>
        <saturation>256.0</saturation>
        <value>256.0</value>
      </threshold_2>
      <threshold_3 type="lower">
        <hue>0.0</hue>
        <saturation>124.0</saturation>
        <value>116.0</value>
      </threshold_3>
      <threshold_4 type="upper">
        <hue>1.0</hue>
        <saturation>256.0</saturation>
        <value>256.0</value>
      </threshold_4>
    </thresholds>
  </color>
  <color name="green" finger="ring">
    <thresholds count="2">
      <threshold_1 type="lower">
        <hue>59.0</hue>
        <saturation>105.0</saturation>
        <value>97.0</value>
      </threshold_1>
      <threshold_2 type="upper">
        <hue>71.0</hue>
        <saturation>256.0</saturation>
        <value>256.0</value>
      </threshold_2>
    </thresholds>
  </color>
  <color name="orange" finger="little">
    <thresholds count="2">
      <threshold_1 type="lower">
        <hue>6.0</hue>
        <saturation>125.0</saturation>
        <value>122.0</value>
      </threshold_1>
      <threshold_2 type="upper">
        <hue>18.0</hue>
        <saturation>256.0</saturation>
        <value>256.0</value>
      </threshold_2>
    </thresholds>
  </color>
</color_thresholds>
