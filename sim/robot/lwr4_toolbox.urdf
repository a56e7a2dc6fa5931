<?xml version="1.0"?>
<!--
  COMPARISON SET, not the shipped arm: the Robotics Toolbox link dynamics
  (sim.robot.arm.TOOLBOX_URDF_PATH); the arm the loop runs is lwr4.urdf.

  KUKA LWR 4(+) 7-DoF arm, fixed base, with a rigid hand at the flange.
  Plain URDF (no transmissions, no gazebo tags); written for this project.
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

  LINK DYNAMICS, SOURCE: the per-link masses, centres of mass and inertia
  tensors of C. Gaz, F. Flacco, A. De Luca, "Identifying the dynamic model
  used by the KUKA LWR: a reverse engineering approach", ICRA 2014, could
  NOT be found in any public copy searched (that paper identifies dynamic
  coefficients; no per-link table of it was found). The values used are
  the "best published" fallback: Peter Corke's Robotics Toolbox for MATLAB
  (RTB 10.x), model script mdl_LWR.m (models/mdl_LWR.m; the version that
  defines dynamics with Revolute(..., 'I', 'r', 'm'), copyright 1993-2017,
  which itself cites Gaz, Flacco, De Luca, ICRA 2014 as its reference):
      m = 4, 4, 3, 2.7, 1.7, 1.8, 0.3 kg (total 17.5 kg)
      r_i (CoM) and I_i (about the CoM, products zero) as quoted per link.
  The copy of mdl_LWR.m in petercorke/robotics-toolbox-matlab stored in the
  searched index (commit 45e5a0b4) is kinematics-only; the dynamic version
  was read from another stored copy of the same file whose repository the
  index did not name.

  CONSISTENCY FIX (what changed, for all seven links): RTB's convention is
  that r and I are given in the standard-DH frame i. Taken that way the
  published set is implausible: the CoMs of links 1 and 3 lie 0.12 and
  0.13 m off the arm along the next joint axis (outside the ~0.07 m link
  radius), link 7's lies beyond the flange, and the smallest principal
  moment of every elongated link is about a transverse axis. The whole set
  is instead consistent with being expressed in the frame at joint i
  (origin on the joint-i axis at DH frame i-1, z = joint-i axis, i.e. DH
  frame i-1 turned by q_i, the usual URDF/modified-DH link frame): there
  the CoMs of the roll links 1, 3, 5, 7 lie along their own joint axis
  inside the link, and the smallest principal moment of links 2-6 is about
  the link's long axis. Every link's r and I were therefore transformed
  from that joint frame J_i into DH frame i (= the URDF link frame):
      c_i = Rx(alpha_i)^T (r - d_i z),   I_i = Rx(alpha_i)^T I Rx(alpha_i)
  (for alpha = +-pi/2 this only permutes/negates components). Masses are
  unchanged. All published tensors are diagonal, positive and already
  satisfy the triangle inequality (I_xx + I_yy >= I_zz etc.); the
  transformation is a rotation, so no moment needed clipping or raising.
  (Public copies of the Gaz et al. set are reported to have tensors of
  links 1, 5, 6, 7 that are not positive definite; that set was not found
  and is not used here.)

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
    <!-- Source: RTB mdl_LWR.m link 1 (after Gaz et al. ICRA 2014): m = 4 kg,
         r = (0, -0.03, 0.12) m, I = diag(0.0038166, 0.0038166, 0.0036) kg m^2.
         Change: r and I transformed from the joint-1 frame (= DH frame 0) to
         DH frame 1: c = Rx(pi/2)^T (r - 0.31 z) = (0, -0.19, 0.03), i.e. 0.12 m
         above the base on the joint-1 axis, inside link 1 (which spans y from
         -0.31 to 0 in frame 1); I = diag(Ixx, Izz, Iyy) of the published one
         (its Izz, about the joint-1 axis, becomes Iyy). Tensor already
         consistent (triangle inequality holds); not otherwise changed. -->
    <inertial>
      <origin xyz="0 -0.19 0.03" rpy="0 0 0"/>
      <mass value="4.0"/>
      <inertia ixx="0.0038166" ixy="0" ixz="0" iyy="0.0036" iyz="0" izz="0.0038166"/>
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
    <!-- Source: RTB mdl_LWR.m link 2 (after Gaz et al. ICRA 2014): m = 4 kg,
         r = (0.0003, 0.059, 0.042) m, I = diag(0.05, 0.018, 0.044) kg m^2.
         Change: transformed from the joint-2 frame (DH frame 1 turned by q2)
         to DH frame 2 (a pure rotation, d_2 = 0): c = Rx(-pi/2)^T r =
         (0.0003, -0.042, 0.059), 0.059 m up the upper arm (z_2 points to the
         elbow); I = diag(Ixx, Izz, Iyy) = diag(0.05, 0.044, 0.018), the
         smallest moment now about the upper-arm axis. Tensor already
         consistent; not otherwise changed. -->
    <inertial>
      <origin xyz="0.0003 -0.042 0.059" rpy="0 0 0"/>
      <mass value="4.0"/>
      <inertia ixx="0.05" ixy="0" ixz="0" iyy="0.044" iyz="0" izz="0.018"/>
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
    <!-- Source: RTB mdl_LWR.m link 3 (after Gaz et al. ICRA 2014): m = 3 kg,
         r = (0, 0.03, 0.13) m, I = diag(0.08, 0.075, 0.01) kg m^2.
         Change: transformed from the joint-3 frame (origin at the shoulder,
         z = upper-arm axis) to DH frame 3 (at the elbow):
         c = Rx(-pi/2)^T (r - 0.40 z) = (0, 0.27, 0.03), on the upper arm
         0.13 m from the shoulder (taken as published, the CoM would sit 0.13 m
         off the arm along the elbow axis); I = diag(Ixx, Izz, Iyy) =
         diag(0.08, 0.01, 0.075), smallest moment about the upper-arm axis
         (y_3). Tensor already consistent; not otherwise changed. -->
    <inertial>
      <origin xyz="0 0.27 0.03" rpy="0 0 0"/>
      <mass value="3.0"/>
      <inertia ixx="0.08" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.075"/>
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
    <!-- Source: RTB mdl_LWR.m link 4 (after Gaz et al. ICRA 2014): m = 2.7 kg,
         r = (0, 0.007, 0.034) m, I = diag(0.03, 0.01, 0.029) kg m^2.
         Change: transformed from the joint-4 frame to DH frame 4 (pure
         rotation, d_4 = 0): c = Rx(pi/2)^T r = (0, 0.034, -0.007), at the
         elbow; I = diag(Ixx, Izz, Iyy) = diag(0.03, 0.029, 0.01), smallest
         moment about the forearm axis (z_4). Tensor already consistent; not
         otherwise changed. -->
    <inertial>
      <origin xyz="0 0.034 -0.007" rpy="0 0 0"/>
      <mass value="2.7"/>
      <inertia ixx="0.03" ixy="0" ixz="0" iyy="0.029" iyz="0" izz="0.01"/>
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
    <!-- Source: RTB mdl_LWR.m link 5 (after Gaz et al. ICRA 2014): m = 1.7 kg,
         r = (0.0001, 0.021, 0.076) m, I = diag(0.02, 0.018, 0.005) kg m^2.
         Change: transformed from the joint-5 frame (origin at the elbow,
         z = forearm axis) to DH frame 5 (at the wrist):
         c = Rx(pi/2)^T (r - 0.39 z) = (0.0001, -0.314, -0.021), on the
         forearm 0.076 m from the elbow; I = diag(Ixx, Izz, Iyy) =
         diag(0.02, 0.005, 0.018), smallest moment about the forearm axis
         (y_5). Tensor already consistent; not otherwise changed. -->
    <inertial>
      <origin xyz="0.0001 -0.314 -0.021" rpy="0 0 0"/>
      <mass value="1.7"/>
      <inertia ixx="0.02" ixy="0" ixz="0" iyy="0.005" iyz="0" izz="0.018"/>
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
    <!-- Source: RTB mdl_LWR.m link 6 (after Gaz et al. ICRA 2014): m = 1.8 kg,
         r = (0, 0.0006, 0.0004) m, I = diag(0.005, 0.0036, 0.0047) kg m^2.
         Change: transformed from the joint-6 frame to DH frame 6 (pure
         rotation, d_6 = 0): c = Rx(-pi/2)^T r = (0, -0.0004, 0.0006), at the
         wrist centre; I = diag(Ixx, Izz, Iyy) = diag(0.005, 0.0047, 0.0036),
         smallest moment about z_6 (towards the flange). Tensor already
         consistent; not otherwise changed. -->
    <inertial>
      <origin xyz="0 -0.0004 0.0006" rpy="0 0 0"/>
      <mass value="1.8"/>
      <inertia ixx="0.005" ixy="0" ixz="0" iyy="0.0047" iyz="0" izz="0.0036"/>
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
    <!-- Source: RTB mdl_LWR.m link 7 (after Gaz et al. ICRA 2014): m = 0.3 kg,
         r = (0, 0, 0.02) m, I = diag(0.001, 0.001, 0.001) kg m^2.
         Change: transformed from the joint-7 frame (origin at the wrist
         centre, DH frame 6 turned by q7) to DH frame 7 (the flange, 0.078 m
         further along z): c = r - 0.078 z = (0, 0, -0.058), between wrist and
         flange (taken as published it would lie 0.02 m beyond the flange,
         inside the hand). I unchanged (isotropic, axes parallel). -->
    <inertial>
      <origin xyz="0 0 -0.058" rpy="0 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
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
