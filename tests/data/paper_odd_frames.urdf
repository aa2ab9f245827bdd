<?xml version="1.0"?>
<!-- written by tests/data/generate.py -->
<robot name="paper_odd_frames">
  <link name="base_link"/>
  <link name="l1"/>
  <link name="l2"/>
  <link name="l3"/>
  <link name="l4"/>
  <link name="l5"/>
  <link name="l6"/>
  <link name="l7"/>
  <link name="l5_cover"/>
  <link name="sensor"/>
  <link name="flange_tool"/>
  <joint name="j1" type="revolute">
    <parent link="base_link"/>
    <child link="l1"/>
    <origin xyz="0.09776916888968831 -0.0521530879718455 0.21365238458082544" rpy="-0.05445100083833905 -0.21667455708891942 1.0159654599660084"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="1" velocity="1"/>
  </joint>
  <joint name="j2" type="revolute">
    <parent link="l1"/>
    <child link="l2"/>
    <origin xyz="0.0011682550269259476 0.002763182982008658 -0.0040000000000000036" rpy="-1.5707963267948934 1.5415926535897932 2.7415926535897963"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit lower="-2.0" upper="2.0" effort="1" velocity="1"/>
  </joint>
  <joint name="j3" type="continuous">
    <parent link="l2"/>
    <child link="l3"/>
    <origin xyz="0.00907192242851157 0.017824147201228713 0.0050000000000000044" rpy="2.190952012298169e-17 5.979382819869391e-19 -2.4831853071795864"/>
    <axis xyz="0.0 0.0 -1.0"/>
    <limit effort="1" velocity="1"/>
  </joint>
  <joint name="j4" type="revolute">
    <parent link="l3"/>
    <child link="l4"/>
    <origin xyz="-0.012484405096414311 -0.027278922804770456 0.002999999999999975" rpy="0.7407556905242266 -0.3024329091965399 -1.4659202900420856"/>
    <axis xyz="0.2978435767000479 0.644217687237691 0.7044663052755917"/>
    <limit lower="-3.2" upper="3.2" effort="1" velocity="1"/>
  </joint>
  <joint name="j5" type="revolute">
    <parent link="l4"/>
    <child link="l5"/>
    <origin xyz="-0.007436561030171568 -0.015214866878263275 0.00996019005447488" rpy="0.6572343489498561 0.4593873611928065 -0.9818613216398709"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit lower="-2.9670597283903604" upper="2.9670597283903604" effort="1" velocity="1"/>
  </joint>
  <joint name="cover_joint" type="fixed">
    <parent link="l5"/>
    <child link="l5_cover"/>
    <origin xyz="0.0010000000000000009 0.0020000000000000018 2.7755575615628914e-17" rpy="0.30000000000000004 -2.0204773252586558e-17 3.31521975847672e-17"/>
  </joint>
  <joint name="j6" type="continuous">
    <parent link="l5_cover"/>
    <child link="l6"/>
    <origin xyz="-0.00011343938001598386 -0.004353156193954377 0.002393340612540845" rpy="-1.0495031321262356 -0.9680489365865879 3.0128555321700015"/>
    <axis xyz="0.0 0.0 -1.0"/>
    <limit effort="1" velocity="1"/>
  </joint>
  <joint name="j7" type="revolute">
    <parent link="l6"/>
    <child link="l7"/>
    <origin xyz="-0.0019271163708343697 -0.0005349976572491671 -0.0030000000000000027" rpy="-0.9350616429532432 -0.29348252778724837 0.6444072442122087"/>
    <axis xyz="-0.8912073600614354 0.0 0.4535961214255773"/>
    <limit lower="-6.0" upper="6.0" effort="1" velocity="1"/>
  </joint>
  <joint name="sensor_joint" type="fixed">
    <parent link="l2"/>
    <child link="sensor"/>
    <origin xyz="0.01 0.0 0.0" rpy="0.0 -0.0 0.5"/>
  </joint>
  <joint name="tool_joint" type="fixed">
    <parent link="l7"/>
    <child link="flange_tool"/>
    <origin xyz="-0.02762322432413661 -0.008084964038195912 0.00745592612889277" rpy="1.8 0.47079632679489647 -1.6163334567522607e-16"/>
  </joint>
</robot>
