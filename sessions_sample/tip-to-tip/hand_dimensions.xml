<?xml version="1.0" encoding="UTF-8"?>
<hand_dimensions>
  <bone_dimensions>
    <thumb>
      <bone name="carpal">
        <length>45.0</length>
      </bone>
      <bone name="metacarpal">
        <length>49.5</length>
      </bone>
      <bone name="proximal">
        <length>40.5</length>
      </bone>
      <bone name="distal">
        <length>31.5</length>
      </bone>
    </thumb>
    <index>
      <bone name="metacarpal">
        <length>95.0</length>
      </bone>
      <bone name="proximal">
        <length>49.0</length>
      </bone>
      <bone name="middle">
        <length>27.0</length>
      </bone>
      <bone name="distal">
        <length>22.0</length>
      </bone>
    </index>
    <middle>
      <bone name="metacarpal">
        <length>90.5</length>
      </bone>
      <bone name="proximal">
        <length>53.0</length>
      </bone>
      <bone name="middle">
        <length>34.0</length>
      </bone>
      <bone name="distal">
        <length>23.5</length>
      </bone>
    </middle>
    <ring>
      <bone name="metacarpal">
        <length>86.0</length>
      </bone>
      <bone name="proximal">
        <length>50.0</length>
      </bone>
      <bone name="middle">
        <length>31.5</length>
      </bone>
      <bone name="distal">
        <length>23.0</length>
      </bone>
    </ring>
    <little>
      <bone name="metacarpal">
        <length>82.0</length>
      </bone>
      <bone name="proximal">
        <length>40.0</length>
      </bone>
      <bone name="middle">
        <length>23.0</length>
      </bone>
      <bone name="distal">
        <length>22.0</length>
      </bone>
    </little>
  </bone_dimensions>
  <joint_dimensions>
    <wrist>
      <offset>30.0</offset>
      <joint name="ru">
        <diameter>42.0</diameter>
      </joint>
    </wrist>
    <thumb>
      <joint name="cmc">
        <diameter>25.0</diameter>
      </joint>
      <joint name="mcp">
        <diameter>23.5</diameter>
      </joint>
      <joint name="ip">
        <diameter>16.0</diameter>
      </joint>
      <fingertip>
        <diameter>9.5</diameter>
      </fingertip>
    </thumb>
    <index>
      <joint name="mcp">
        <diameter>25.0</diameter>
      </joint>
      <joint name="pip">
        <diameter>16.0</diameter>
      </joint>
      <joint name="dip">
        <diameter>12.0</diameter>
      </joint>
      <fingertip>
        <diameter>9.0</diameter>
      </fingertip>
    </index>
    <middle>
      <joint name="mcp">
        <diameter>27.5</diameter>
      </joint>
      <joint name="pip">
        <diameter>17.5</diameter>
      </joint>
      <joint name="dip">
        <diameter>13.0</diameter>
      </joint>
      <fingertip>
        <diameter>9.5</diameter>
      </fingertip>
    </middle>
    <ring>
      <joint name="mcp">
        <diameter>25.0</diameter>
      </joint>
      <joint name="pip">
        <diameter>16.5</diameter>
      </joint>
      <joint name="dip">
        <diameter>12.0</diameter>
      </joint>
      <fingertip>
        <diameter>9.0</diameter>
      </fingertip>
    </ring>
    <little>
      <joint name="mcp">
        <diameter>22.0</diameter>
      </joint>
      <joint name="pip">
        <diameter>15.0</diameter>
      </joint>
      <joint name="dip">
        <diameter>10.5</diameter>
      </joint>
      <fingertip>
        <diameter>8.0</diameter>
      </fingertip>
    </little>
  </joint_dimensions>
  <markers>
    <finger>
      <diameter>6.0</diameter>
    </finger>
    <wrist>
      <diameter>15.0</diameter>
    </wrist>
  </markers>
</hand_dimensions>
