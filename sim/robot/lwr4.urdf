<?xml version="1.0"?>
<!--
  KUKA LWR 4(+) 7-DoF arm, fixed base, with a rigid hand at the flange.
  Plain URDF (no transmissions, no gazebo tags); written for this project.
  The identified link dynamics; lwr4_toolbox.urdf holds the Robotics
  Toolbox set for comparison (identical otherwise).
  Checked by tests/test_arm_description.py (consistency of every inertia,
  limits, URDF forward kinematics = DH product, Pinocchio = adam).

  KINEMATICS: standard Denavit-Hartenberg, T_i = Rz(q_i) Tz(d_i) Tx(a_i) Rx(alpha_i)

      i   a_i [m]  alpha_i   d_i [m]   theta offset
      1   0        +pi/2     0.310     0
      2   0        -pi/2     0         0
      3   0        -pi/2     0.400     0
      4   0        +pi/2     0         0
      5   0        +pi/2     0.390     0
      6   0        -pi/2     0         0
      7   0         0        0.078     0     (0.078 m = flange offset)

  Frames: lwr_base = DH frame 0 (joint 1 axis = its z); lwr_link_i = DH
  frame i EXACTLY. Because URDF applies a joint's rotation after its fixed
  origin, each joint carries the fixed part of ITS OWN DH transform:
      joint_i origin = Tz(d_i) Rx(alpha_i)   (xyz = 0 0 d_i, rpy = alpha_i 0 0)
      joint_i axis   = Rx(-alpha_i) z = (0, sin alpha_i, cos alpha_i)
  (Rz(q) Tz(d) Rx(alpha) = Tz(d) Rx(alpha) Rot(Rx(-alpha) z, q)), so the axis
  is (0 1 0) for alpha = +pi/2, (0 -1 0) for alpha = -pi/2, (0 0 1) for
  alpha = 0; in the parent frame it is always the parent's z, as DH requires.
  d_7 is therefore already inside joint 7: lwr_link_7 = DH frame 7 = the
  flange frame, and lwr_flange is attached to it by an identity fixed joint.
  hand = hand_ee = lwr_flange * Tz(0.060) * Ry(pi): the hand's {EE} frame,
  0.060 m out along the flange z (sensor + mount height), z_ee = -z_flange,
  y_ee = y_flange.

  LIMITS (KUKA LWR 4+ specification values):
      position +-170, +-120, +-170, +-120, +-170, +-120, +-170 deg
      effort   176, 176, 100, 100, 100, 38, 38 N m
      velocity 110, 110, 128, 128, 204, 184, 184 deg/s (written in rad/s)

  LINK DYNAMICS, SOURCE: the identified per-link set of C. Gaz, F. Flacco,
  A. De Luca, "Extracting feasible robot parameters from dynamic
  coefficients using nonlinear optimization methods", IEEE ICRA 2016
  (masses, centres of mass and inertia tensors that reproduce the LWR's
  identified dynamic coefficients of Gaz, Flacco, De Luca, ICRA 2014):
      m = 4.1948152162, 4.2996847737, 3.658530333, 2.3846673548,
          1.7035567183, 0.4000713156, 0.6501439811 kg (total 17.29 kg).
  The numbers were read from the public copy model/kuka_lwr4_gaz.urdf of
  the FloBaRoID repository (github.com/kjyv/FloBaRoID, commit 1aad0837),
  whose header cites that paper; the paper's own table was not available.
  Each link below quotes the published value beside the one used.
  (The Robotics Toolbox set this file carried before is kept for
  comparison in lwr4_toolbox.urdf.)

  FRAMES (decided link by link): the public copy places the numbers in link
  frames that are all parallel to its base at q = 0 (z along the arm), but
  there several are implausible: link 1's CoM lies below its own joint,
  link 3's 0.114 m and link 5's 0.055 m sideways off a vertical arm (the
  links are ~0.07 m in radius), link 7's beyond the flange, and the
  smallest principal moment of links 1, 3, 5 is about a transverse axis.
  Read in standard-DH frames with our a_i = 0 and alpha_i (the convention
  in which Gaz et al. model the LWR; their table itself was not available
  here, so the frame is decided by plausibility) every value is plausible: link 1's CoM 0.01 m above the shoulder axis and 0.043 m off
  the joint-1 axis, link 2's 0.082 m up the upper arm (z_2), link 3's
  0.114 m from the elbow back along the upper arm (y_3), link 4's 0.149 m
  along the forearm (z_4), link 5's 0.055 m from the wrist back along the
  forearm (y_5), and the smallest moment of links 1, 2, 3, 5 is about the
  link's long axis (y_1, z_2, y_3, y_5). So the values are taken as given
  in DH frame i, which for links 1-6 IS our URDF link frame (a different
  base-frame height only moves frame 0): CoMs and tensors unchanged.
  Link 7 is the one frame that differs: its CoM is plausible only in a DH
  frame 7 at the wrist centre (d_7 = 0, the flange offset left to the
  tool; ours has d_7 = 0.078 m, the flange), so it is moved,
  c = r - 0.078 z (6.4 mm inside the flange instead of 0.072 m beyond it,
  inside the hand); its tensor is unchanged (parallel axes).
  Link 6 (CoM 0.059 m along the joint-6 axis, 0.045 m back) is about as
  plausible in either reading; taken in DH frame 6 like the rest.
  The tensors are read as inertias about the CoM (the URDF's convention and
  the public copy's): read about the frame origin instead, link 3's
  I_xx about its CoM would be 0.04695 - m*0.1137^2 < 0.

  CONSISTENCY FIX (inertia tensors). As published, only link 4's tensor is
  physically consistent; the others hold placeholder entries (0.01, 0.05,
  -0.005, 0: round numbers among ten-digit identified ones) that make
  them indefinite or break the triangle inequality. Method, per link:
  identified entries are kept; a placeholder PRODUCT of inertia becomes 0
  (its value for a body symmetric about the link axes); a placeholder
  MOMENT becomes the larger of the link's two identified moments, the
  middle of the range |a - b| .. a + b the triangle inequality allows (for
  links 2 and 3, whose placeholder is a transverse moment, the link's other
  transverse moment: a body round about its long axis); link 1, with both
  transverse moments placeholders, gets those of a uniform solid cylinder
  of its mass, radius 0.07 m and length 0.20 m (the LWR's link radius and
  joint spacing): m (3 R^2 + L^2) / 12 = 0.0191213660 kg m^2. Link 6 is the
  one link whose identified entries contradict each other (I_yz =
  -0.00106 needs I_xx >= 2 |I_yz|, I_xx = 0.00053): its tensor is replaced
  by the nearest consistent one, with Sigma = tr(I)/2 E - I (the mass's
  second moments, which must be positive semidefinite) changed to the
  Frobenius-nearest matrix with eigenvalues at least 1 % of its largest
  (eigenvalues raised, eigenvectors kept) and I = tr(Sigma) E - Sigma.
  What changed is said at each link. Every resulting tensor is positive
  definite and its principal moments satisfy the triangle inequality
  (tests/test_arm_description.py).

  HAND (link "hand", frame = hand_ee): composed from assumed parts, see the
  comment at that link; 0.57179 kg in total.
-->
<robot name="kuka_lwr4_hand">

  <!-- DH frame 0: the arm's base; joint 1 axis = z. No inertial: the base is fixed. -->
  <link name="lwr_base"/>

  <!-- joint 1: Tz(0.310) Rx(+pi/2), axis Rx(-pi/2) z = (0 1 0) -->
  <joint name="lwr_joint_1" type="revolute">
    <parent link="lwr_base"/>
    <child link="lwr_link_1"/>
    <origin xyz="0 0 0.31" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.9670597283903604" upper="2.9670597283903604" effort="176" velocity="1.9198621771937625"/>
  </joint>

  <link name="lwr_link_1">
    <!-- Source: Gaz et al. ICRA 2016 link 1 (public copy, see header):
         m = 4.1948152162 kg, r = (-0.0216387515, 0.01, -0.0376881829) m
         (y = 0.01 m is as published; it may itself be a placeholder),
         I: ixx 0.01, ixy 0.01, ixz 0.01, iyy 0.0018932828, iyz 0.01,
         izz 0.01 kg m^2 (indefinite: eigenvalues -0.0058, 0, 0.028).
         Frame: DH frame 1 = this link frame; CoM unchanged.
         Change: the placeholders ixy, ixz, iyz = 0.01 -> 0; ixx, izz = 0.01
         (transverse) -> 0.0191213660, the solid cylinder of the header; iyy
         (about the joint-1 axis y_1, identified) kept. -->
    <inertial>
      <origin xyz="-0.0216387515 0.01 -0.0376881829" rpy="0 0 0"/>
      <mass value="4.1948152162"/>
      <inertia ixx="0.019121366" ixy="0" ixz="0" iyy="0.0018932828" iyz="0" izz="0.019121366"/>
    </inertial>
  </link>

  <!-- joint 2: Tz(0) Rx(-pi/2), axis Rx(pi/2) z = (0 -1 0) -->
  <joint name="lwr_joint_2" type="revolute">
    <parent link="lwr_link_1"/>
    <child link="lwr_link_2"/>
    <origin xyz="0 0 0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-2.0943951023931953" upper="2.0943951023931953" effort="176" velocity="1.9198621771937625"/>
  </joint>

  <link name="lwr_link_2">
    <!-- Source: Gaz et al. ICRA 2016 link 2 (public copy, see header):
         m = 4.2996847737 kg, r = (0.0003284751, -0.0041132249, 0.0823647642) m,
         I: ixx 0.0474108647, ixy -0.00000621, ixz 0.0001166457, iyy 0.05,
         iyz -0.0009141575, izz 0.001601901 kg m^2 (triangle inequality
         broken by iyy).
         Frame: DH frame 2 = this link frame; CoM unchanged.
         Change: iyy = 0.05 (placeholder, transverse) -> 0.0474108647 = ixx,
         the other transverse moment; the rest kept. -->
    <inertial>
      <origin xyz="0.0003284751 -0.0041132249 0.0823647642" rpy="0 0 0"/>
      <mass value="4.2996847737"/>
      <inertia ixx="0.0474108647" ixy="-0.00000621" ixz="0.0001166457" iyy="0.0474108647" iyz="-0.0009141575" izz="0.001601901"/>
    </inertial>
  </link>

  <!-- joint 3: Tz(0.400) Rx(-pi/2), axis (0 -1 0) -->
  <joint name="lwr_joint_3" type="revolute">
    <parent link="lwr_link_2"/>
    <child link="lwr_link_3"/>
    <origin xyz="0 0 0.4" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-2.9670597283903604" upper="2.9670597283903604" effort="100" velocity="2.234021442552742"/>
  </joint>

  <link name="lwr_link_3">
    <!-- Source: Gaz et al. ICRA 2016 link 3 (public copy, see header):
         m = 3.658530333 kg, r = (0.0002593328, 0.1137431845, -0.000100257) m,
         I: ixx 0.0469510749, ixy -0.000271431, ixz 4.09e-8,
         iyy 0.0008344566, iyz -0.000577228, izz 0.05 kg m^2 (triangle
         inequality broken by izz).
         Frame: DH frame 3 = this link frame (y_3 from the elbow back along
         the upper arm); CoM unchanged.
         Change: izz = 0.05 (placeholder, transverse) -> 0.0469510749 = ixx,
         the other transverse moment; the rest kept. -->
    <inertial>
      <origin xyz="0.0002593328 0.1137431845 -0.000100257" rpy="0 0 0"/>
      <mass value="3.658530333"/>
      <inertia ixx="0.0469510749" ixy="-0.000271431" ixz="4.09e-8" iyy="0.0008344566" iyz="-0.000577228" izz="0.0469510749"/>
    </inertial>
  </link>

  <!-- joint 4: Tz(0) Rx(+pi/2), axis (0 1 0) -->
  <joint name="lwr_joint_4" type="revolute">
    <parent link="lwr_link_3"/>
    <child link="lwr_link_4"/>
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.0943951023931953" upper="2.0943951023931953" effort="100" velocity="2.234021442552742"/>
  </joint>

  <link name="lwr_link_4">
    <!-- Source: Gaz et al. ICRA 2016 link 4 (public copy, see header):
         m = 2.3846673548 kg, r = (-0.0014648843, -0.0000461, 0.148580959) m,
         I: ixx 0.0124233226, ixy 0.000000225, ixz -0.0005187982,
         iyy 0.0072708907, iyz -0.0005484476, izz 0.0099884782 kg m^2.
         Frame: DH frame 4 = this link frame; CoM unchanged.
         Change: none (the tensor is consistent as published). -->
    <inertial>
      <origin xyz="-0.0014648843 -0.0000461 0.148580959" rpy="0 0 0"/>
      <mass value="2.3846673548"/>
      <inertia ixx="0.0124233226" ixy="0.000000225" ixz="-0.0005187982" iyy="0.0072708907" iyz="-0.0005484476" izz="0.0099884782"/>
    </inertial>
  </link>

  <!-- joint 5: Tz(0.390) Rx(+pi/2), axis (0 1 0) -->
  <joint name="lwr_joint_5" type="revolute">
    <parent link="lwr_link_4"/>
    <child link="lwr_link_5"/>
    <origin xyz="0 0 0.39" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.9670597283903604" upper="2.9670597283903604" effort="100" velocity="3.5604716740684323"/>
  </joint>

  <link name="lwr_link_5">
    <!-- Source: Gaz et al. ICRA 2016 link 5 (public copy, see header):
         m = 1.7035567183 kg, r = (-0.0003791484, -0.0553526131, -0.0101255137) m,
         I: ixx 0.006322648, ixy -0.0002163196, ixz 0.00000652,
         iyy 0.0012020203, iyz -0.005, izz 0.0070806218 kg m^2 (indefinite).
         Frame: DH frame 5 = this link frame (y_5 along the forearm, the
         wrist at the origin); CoM unchanged.
         Change: iyz = -0.005 (placeholder) -> 0; the rest kept. -->
    <inertial>
      <origin xyz="-0.0003791484 -0.0553526131 -0.0101255137" rpy="0 0 0"/>
      <mass value="1.7035567183"/>
      <inertia ixx="0.006322648" ixy="-0.0002163196" ixz="0.00000652" iyy="0.0012020203" iyz="0" izz="0.0070806218"/>
    </inertial>
  </link>

  <!-- joint 6: Tz(0) Rx(-pi/2), axis (0 -1 0) -->
  <joint name="lwr_joint_6" type="revolute">
    <parent link="lwr_link_5"/>
    <child link="lwr_link_6"/>
    <origin xyz="0 0 0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-2.0943951023931953" upper="2.0943951023931953" effort="38" velocity="3.2114058236695664"/>
  </joint>

  <link name="lwr_link_6">
    <!-- Source: Gaz et al. ICRA 2016 link 6 (public copy, see header):
         m = 0.4000713156 kg, r = (0.0020739022, 0.0586184696, -0.044799983) m,
         I: ixx 0.0005278646, ixy 0.0000483, ixz -0.0000375, iyy 0,
         iyz -0.0010605344, izz 0.0034899625 kg m^2 (indefinite).
         Frame: DH frame 6 = this link frame; CoM unchanged.
         Change: iyy = 0 (placeholder) -> 0.0034899625 = izz, as the header's
         rule; the tensor is then still inconsistent (I_xx < 2 |I_yz|) and
         is replaced by the nearest consistent one (header: Sigma's
         eigenvalues -0.000798, 0.001324, 0.003227 kg m^2 raised to at
         least 0.0000323): ixx +0.000830, ixy -0.0000088, ixz +0.0000088,
         iyy +0.000415, iyz +0.000415, izz +0.000415 kg m^2; principal
         moments 0.0013567, 0.0032592, 0.0045514 kg m^2. -->
    <inertial>
      <origin xyz="0.0020739022 0.0586184696 -0.044799983" rpy="0 0 0"/>
      <mass value="0.4000713156"/>
      <inertia ixx="0.0013574627" ixy="0.0000394541" ixz="-0.0000286551" iyy="0.0039049051" iyz="-0.0006457354" izz="0.0039049952"/>
    </inertial>
  </link>

  <!-- joint 7: Tz(0.078) Rx(0), axis (0 0 1); its child frame is DH frame 7 = the flange -->
  <joint name="lwr_joint_7" type="revolute">
    <parent link="lwr_link_6"/>
    <child link="lwr_link_7"/>
    <origin xyz="0 0 0.078" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9670597283903604" upper="2.9670597283903604" effort="38" velocity="3.2114058236695664"/>
  </joint>

  <link name="lwr_link_7">
    <!-- Source: Gaz et al. ICRA 2016 link 7 (public copy, see header):
         m = 0.6501439811 kg, r = (-0.0004601303, 0.0014789221, 0.0715608282) m,
         I: ixx 0, ixy -0.000000577, ixz 0, iyy 0.0000323, iyz 0,
         izz 0.0001187527 kg m^2 (singular, triangle inequality broken).
         Frame: their DH frame 7 has its origin at the wrist centre
         (d_7 = 0), ours at the flange, 0.078 m further along the same z:
         c = r - 0.078 z = (-0.0004601303, 0.0014789221, -0.0064391718) m,
         6.4 mm inside the flange. I: parallel axes, not rotated.
         Change: ixx = 0 (placeholder) -> 0.0001187527 = izz, as the
         header's rule; ixz, iyz = 0 kept (0 is also the estimate). -->
    <inertial>
      <origin xyz="-0.0004601303 0.0014789221 -0.0064391718" rpy="0 0 0"/>
      <mass value="0.6501439811"/>
      <inertia ixx="0.0001187527" ixy="-0.000000577" ixz="0" iyy="0.0000323" iyz="0" izz="0.0001187527"/>
    </inertial>
  </link>

  <!-- DH frame 7 coincides with lwr_link_7 (d_7 is inside joint 7). -->
  <joint name="lwr_flange_joint" type="fixed">
    <parent link="lwr_link_7"/>
    <child link="lwr_flange"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>

  <link name="lwr_flange"/>

  <!-- hand frame = hand_ee frame: 0.060 m out along z_flange, turned by pi about y_flange -->
  <joint name="hand_joint" type="fixed">
    <parent link="lwr_flange"/>
    <child link="hand"/>
    <origin xyz="0 0 0.06" rpy="0 3.141592653589793 0"/>
  </joint>

  <link name="hand">
    <!-- The rigid hand, all parts rigidly fixed to the flange. Coordinates in
         the hand (= hand_ee) frame: z_ee = -z_flange, so the flange face is at
         z = +0.060 and "below" the hand_ee origin is -z. Every value below is
         an ASSUMPTION of this model (no measured hand data):
         1. wrist F/T sensor, tool side: the paper's setup uses a JR3 6-axis
            wrist sensor; taken as a cylinder dia 0.080 m, total height
            0.052 m (z 0.008 .. 0.060); its tool-side half (z 0.008 .. 0.034)
            is counted here with an assumed 0.20 kg (the arm side, assumed
            equal, is not modelled: it lies on the arm side of the sensor);
            solid cylinder, CoM (0, 0, 0.021).
         2. aluminium mounting plate 0.080 x 0.080 x 0.008 m, 2700 kg/m^3,
            z 0 .. 0.008: 0.13824 kg, CoM (0, 0, 0.004).
         3. finger clamp, aluminium block 0.105 (x) x 0.015 (y) x 0.030 (z) m,
            2700 kg/m^3, x -0.0525 .. 0.0525, y -0.015 .. 0, z -0.030 .. 0
            (hangs from the plate; grips the finger roots at y = 0, z = -0.02):
            0.127575 kg, CoM (0, -0.0075, -0.015).
         4. three spring-steel fingers 0.150 (y) x 0.030 (x) x 0.001 (z) m,
            7850 kg/m^3, 0.035325 kg each, side by side at x = -0.035, 0,
            +0.035, mid-plane z = -0.020, extending along +y from the clamp
            face y = 0 to y = 0.150: CoMs (x, 0.075, -0.020).
         Total m = 0.57179 kg; CoM = sum(m_k c_k)/m = (0, 0.0122270633,
         0.0012589150) m. Inertia about the CoM = sum over parts of (own
         inertia about the part's CoM: cylinder m(3R^2+h^2)/12, mR^2/2; box
         m(b^2+c^2)/12 ...) + m_k (|d_k|^2 E - d_k d_k^T), d_k = c_k - CoM
         (parallel-axis theorem). Principal moments 5.1506e-4, 1.05481e-3,
         1.27061e-3 kg m^2 (triangle inequality holds). -->
    <inertial>
      <origin xyz="0 0.0122270633 0.001258915" rpy="0 0 0"/>
      <mass value="0.57179"/>
      <inertia ixx="0.0010548063" ixy="0" ixz="0" iyy="0.0005476128" iyz="0.0001534118" izz="0.0012380573"/>
    </inertial>
  </link>

  <!-- the hand's {EE} frame; coincides with the hand link frame -->
  <joint name="hand_ee_joint" type="fixed">
    <parent link="hand"/>
    <child link="hand_ee"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>

  <link name="hand_ee"/>

</robot>
