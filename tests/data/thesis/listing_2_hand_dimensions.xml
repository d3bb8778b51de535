<?xml version="1.0" encoding="UTF-8"?>
<hand_dimensions>
    <bone_dimensions>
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
    </bone_dimensions>
    <joint_dimensions>
        <wrist>
            <offset>30.0</offset>
            <joint name="ru">
                <diameter>46.0</diameter>
            </joint>
        </wrist>
<thumb>
  <joint name="cmc">
    <diameter>25.0</diameter>
  </joint>
  <joint name="mcp">
    <diameter>23.5</diameter>
  </joint>
  <joint name="ip ">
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
</joint_dimensions>
</hand_dimensions>
