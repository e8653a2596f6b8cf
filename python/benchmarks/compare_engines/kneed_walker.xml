<!--
  The card's kneed walker (docs/model.md §2, §10 defaults) as a planar MuJoCo model.

  Frame: MuJoCo's x is the slope frame's x (along the surface, downhill), z its y
  (normal to the surface, up); the floor is the plane z = 0 and the slope
  eps = 0.03 rad is put into gravity: g (sin eps, 0, -cos eps) with g = 9.81.
  Motion is in the x-z plane: the hip slides in x and z, every hinge turns about y.

  Coordinates (qpos): hip x, hip z, thigh 1, knee 1, thigh 2, knee 2.
  Thigh hinges use the axis (0,-1,0), so their angles are the card's absolute
  angles phi (phi > 0 puts the distal end downhill; the hip body does not rotate).
  Knee hinges use (0,1,0), so a knee angle is the card's kappa = phi_thigh -
  phi_shank (flexion positive), limited to [0, pi/4]: the knee stops, as MuJoCo's
  soft joint limits (not the card's perfectly inelastic stops with latching).

  Bodies (card §2): hip point mass 4 kg; thighs and shanks 0.5 kg uniform rods of
  0.33 m, CoM at 0.165 m from the proximal joint, I = m l^2/12 = 0.0045375 kg m^2
  about y; a 0.02 kg point mass at each ankle (shank end). Round foot: a sphere of
  radius R = 0.13 m centred on the shank axis at l_s - R = 0.20 m below the knee,
  rigid with the shank, the only geometry that touches anything (feet collide with
  the floor only, not with each other). Rolling without slip is approximated by
  MuJoCo's soft frictional contact (condim 3, friction 1.5); the card's friction is
  unlimited and its contact rigid. Tiny inertias (1e-7) stand in for zero where
  MuJoCo needs a positive one; they are not the card's.
-->
<mujoco model="card_kneed_walker">
  <compiler angle="radian" inertiafromgeom="false"/>
  <option timestep="0.001" gravity="0.2942558570 0 -9.8055858311"/>
  <!-- gravity = 9.81 * (sin 0.03, 0, -cos 0.03) -->
  <default>
    <geom contype="0" conaffinity="0" rgba="0.6 0.6 0.7 1"/>
    <joint damping="0" armature="0"/>
  </default>
  <worldbody>
    <geom name="floor" type="plane" size="50 1 0.1" contype="0" conaffinity="1"
          friction="1.5 0 0" condim="3" rgba="0.8 0.8 0.8 1"/>
    <body name="hip" pos="0 0 0">
      <joint name="hip_x" type="slide" axis="1 0 0"/>
      <joint name="hip_z" type="slide" axis="0 0 1"/>
      <inertial pos="0 0 0" mass="4.0" diaginertia="1e-7 1e-7 1e-7"/>
      <body name="thigh1">
        <joint name="thigh1" type="hinge" axis="0 -1 0"/>
        <inertial pos="0 0 -0.165" mass="0.5" diaginertia="0.0045375 0.0045375 1e-7"/>
        <geom type="capsule" fromto="0 0 0 0 0 -0.33" size="0.01"/>
        <body name="shank1" pos="0 0 -0.33">
          <joint name="knee1" type="hinge" axis="0 1 0" limited="true" range="0 0.7853981633974483"/>
          <inertial pos="0 0 -0.165" mass="0.5" diaginertia="0.0045375 0.0045375 1e-7"/>
          <geom type="capsule" fromto="0 0 0 0 0 -0.33" size="0.01"/>
          <geom name="foot1" type="sphere" pos="0 0 -0.20" size="0.13" contype="1" conaffinity="0"
                friction="1.5 0 0" condim="3" rgba="0.3 0.5 0.8 0.5"/>
          <body name="ankle1" pos="0 0 -0.33">
            <inertial pos="0 0 0" mass="0.02" diaginertia="1e-7 1e-7 1e-7"/>
          </body>
        </body>
      </body>
      <body name="thigh2">
        <joint name="thigh2" type="hinge" axis="0 -1 0"/>
        <inertial pos="0 0 -0.165" mass="0.5" diaginertia="0.0045375 0.0045375 1e-7"/>
        <geom type="capsule" fromto="0 0 0 0 0 -0.33" size="0.01"/>
        <body name="shank2" pos="0 0 -0.33">
          <joint name="knee2" type="hinge" axis="0 1 0" limited="true" range="0 0.7853981633974483"/>
          <inertial pos="0 0 -0.165" mass="0.5" diaginertia="0.0045375 0.0045375 1e-7"/>
          <geom type="capsule" fromto="0 0 0 0 0 -0.33" size="0.01"/>
          <geom name="foot2" type="sphere" pos="0 0 -0.20" size="0.13" contype="1" conaffinity="0"
                friction="1.5 0 0" condim="3" rgba="0.8 0.5 0.3 0.5"/>
          <body name="ankle2" pos="0 0 -0.33">
            <inertial pos="0 0 0" mass="0.02" diaginertia="1e-7 1e-7 1e-7"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <!-- Stance-knee latches (knee angle held at 0), switched on and off by the
       controller of mujoco_kneed_walker.py: on for the stance knee from heel strike,
       off where the latch would have to pull (the card's unlock rule, §4.1). -->
  <equality>
    <joint name="latch1" joint1="knee1" polycoef="0 0 0 0 0" active="false"/>
    <joint name="latch2" joint1="knee2" polycoef="0 0 0 0 0" active="false"/>
  </equality>
</mujoco>
