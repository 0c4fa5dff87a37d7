<!-- The three-link brachiation robot of the 1994 paper (Table 2, Table 3).
     Numbers here must equal brachiation_mj/params.py: tests/test_model.py proves it.
     Link 1 (arm1) hangs from bar_pivot by the free hinge hook_pivot; the joint lump m0 sits
     on the shoulder axis fixed to arm1; link 3 (torso) turns on shoulder1 relative to arm1,
     link 2 (arm2) on shoulder2 relative to the torso, about the same shoulder axis.
     Hinge axes (0 -1 0) make MuJoCo's joint angles the paper's angles; MuJoCo's qpos order
     is (theta1, theta3, theta2). Each link's frame has its origin at its joint and the link
     along -z. -->
<mujoco model="brachiation_robot">
  <compiler angle="radian" autolimits="true"/>

  <option timestep="0.002" integrator="RK4" gravity="0 0 -9.81">
    <flag energy="enable"/>
  </option>

  <default>
    <default class="robot">
      <joint type="hinge" axis="0 -1 0" damping="0" armature="0" frictionloss="0"/>
      <default class="visual">
        <geom type="capsule" contype="0" conaffinity="0" group="2" density="0" size="0.008"/>
      </default>
      <!-- Robot collision geoms: contype 2, conaffinity 0. They collide only with the bars
           (contype 0, conaffinity 2), never with each other. -->
      <!-- The arms' collision capsules stop 35 mm short of the hand: that is the hook's mouth,
           between the forearm's end and the finger, which the bar enters along the swing. -->
      <default class="collision">
        <geom type="capsule" contype="2" conaffinity="0" group="3" density="0" size="0.008"
              condim="3" friction="0.3 0.005 0.0001" rgba="0.9 0.4 0.1 0.4"/>
        <default class="hook">
          <!-- A hook's finger: a short capsule along the bar (y), touching the bar's surface
               when the hand's tip is on the bar's axis. hook1 sits on the link's axis just
               beyond the hook. hook2 curls over the bar from the trailing side (body -x, 45 deg
               from the link's axis, 14 mm from the tip): the J hook's mouth faces the swing,
               so the bar enters it along the arriving hand's path. -->
          <geom size="0.004"/>
        </default>
      </default>
      <default class="drive">
        <!-- Current-controlled drive: the current limit is the stall current, i.e. the
             stall torque at the motor shaft (actuator force units). -->
        <general forcelimited="true" forcerange="-0.0539 0.0539"/>
      </default>
    </default>
  </default>

  <asset>
    <material name="arm1_mat" rgba="0.20 0.45 0.85 1"/>
    <material name="arm2_mat" rgba="0.85 0.30 0.20 1"/>
    <material name="torso_mat" rgba="0.25 0.65 0.35 1"/>
    <material name="lump_mat" rgba="0.15 0.15 0.15 1"/>
  </asset>

  <worldbody>
    <!-- Link 1 hangs from the pivot bar's axis (the world origin). -->
    <body name="arm1" childclass="robot">
      <joint name="hook_pivot" damping="0.005"/>
      <inertial pos="0 0 -0.191" mass="0.47" diaginertia="0.00809 0.00809 1e-05"/>
      <site name="hook1_tip" pos="0 0 0" size="0.003"/>
      <geom name="arm1_visual" class="visual" fromto="0 0.012 0 0 0.012 -0.295" material="arm1_mat"/>
      <geom name="hook1_visual" class="visual" size="0.004" fromto="0 0.012 0.014 0.012 0.012 0.008" material="arm1_mat"/>
      <geom name="arm1_collision" class="collision" fromto="0 0 -0.035 0 0 -0.295"/>
      <geom name="hook1" class="hook" fromto="0 -0.02 0.014 0 0.02 0.014"/>
      <body name="joint_lump" pos="0 0 -0.295">
        <!-- m0: motors and gears, a point mass on the shoulder axis. -->
        <inertial pos="0 0 0" mass="0.26" diaginertia="0 0 0"/>
        <site name="shoulder" pos="0 0 0" size="0.003"/>
        <geom name="joint_lump_visual" class="visual" type="cylinder" size="0.018 0.025" euler="1.5707963267948966 0 0" material="lump_mat"/>
      </body>
      <body name="torso" pos="0 0 -0.295">
        <joint name="shoulder1"/>
        <inertial pos="0 0 -0.149" mass="0.32" diaginertia="0.00293 0.00293 1e-05"/>
        <site name="torso_tip" pos="0 0 -0.328" size="0.003"/>
        <geom name="torso_visual" class="visual" size="0.012" fromto="0 0 0 0 0 -0.328" material="torso_mat"/>
        <geom name="torso_collision" class="collision" size="0.012" fromto="0 0 0 0 0 -0.328"/>
        <body name="arm2" pos="0 0 0">
          <joint name="shoulder2"/>
          <inertial pos="0 0 -0.054" mass="0.38" diaginertia="0.00283 0.00283 1e-05"/>
          <site name="hook2_tip" pos="0 0 -0.295" size="0.003"/>
          <geom name="arm2_visual" class="visual" fromto="0 -0.012 0 0 -0.012 -0.295" material="arm2_mat"/>
          <geom name="hook2_visual" class="visual" size="0.004" fromto="0 -0.012 -0.295 -0.0098995 -0.012 -0.3048995" material="arm2_mat"/>
          <geom name="arm2_collision" class="collision" fromto="0 0 0 0 0 -0.260"/>
          <geom name="hook2" class="hook" fromto="-0.0098995 -0.02 -0.3048995 -0.0098995 0.02 -0.3048995"/>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <!-- escap 28L28-416E (24 V, 0.0539 N m stall, 5300 rpm = 555.0147 rad/s no load) with an
         R22 gearhead 33.1:1. The control is the armature voltage (V). Order as the
         paper's torques: shoulder2_motor drives theta2 (U2), shoulder1_motor theta3 (U3). -->
    <dcmotor name="shoulder2_motor" class="drive" joint="shoulder2" gear="33.1" ctrlrange="-24 24"
             nominal="24 0.0539 555.0147021341968"/>
    <dcmotor name="shoulder1_motor" class="drive" joint="shoulder1" gear="33.1" ctrlrange="-24 24"
             nominal="24 0.0539 555.0147021341968"/>
  </actuator>

  <keyframe>
    <!-- qpos in MuJoCo order (theta1, theta3, theta2), radians. -->
    <key name="initial" qpos="-0.4363323129985824 0.4363323129985824 -2.705260340591211"/>
    <key name="final" qpos="0.4363323129985824 -0.4363323129985824 2.705260340591211"/>
  </keyframe>
</mujoco>
