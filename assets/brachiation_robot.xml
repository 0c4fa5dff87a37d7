<!-- The three-link brachiation robot of the 1994 paper (Table 2, Table 3).
     Numbers here must equal brachiation_mj/robot/params.py: tests/test_model.py proves it.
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
      <!-- Visual geoms: group 2, collide with nothing, no mass (density 0; each body's mass
           and inertia are its explicit <inertial>). Drawn as the prototype was built (paper
           Fig. 8): arms of aluminium flat bar 25 x 5 mm, the body a 20 mm aluminium tube, all
           three on one shoulder shaft; two escap motors with gearheads on the shoulder axis;
           steel J hooks at the hands. -->
      <default class="visual">
        <geom type="capsule" contype="0" conaffinity="0" group="2" density="0" size="0.008"/>
        <default class="plate">
          <!-- aluminium flat bar: half sizes 12.5 mm (in the plane of motion) x 2.5 mm -->
          <geom type="box" size="0.0125 0.0025 0.13"/>
        </default>
        <default class="boss">
          <!-- a plate's rounded end: a disc on the hinge axis (y) -->
          <geom type="cylinder" size="0.0125 0.0025" euler="1.5707963267948966 0 0"/>
        </default>
        <default class="hook_visual">
          <!-- 8 mm steel rod bent into a J about the bar: centre line 14 mm from the bar's
               axis, so its inner face touches a 10 mm-radius bar -->
          <geom type="capsule" size="0.004" material="steel_mat"/>
        </default>
        <default class="motor_housing">
          <!-- escap 28L28: 28 mm diameter, 52 mm long (assumed typical length) -->
          <geom type="cylinder" size="0.014 0.026" euler="1.5707963267948966 0 0" material="motor_mat"/>
        </default>
        <default class="gearhead">
          <!-- escap R22 gearhead 33.1:1: 22 mm diameter, 32 mm long (assumed, 3 stages) -->
          <geom type="cylinder" size="0.011 0.016" euler="1.5707963267948966 0 0" material="gearhead_mat"/>
        </default>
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
    <!-- Link colours: anodised aluminium tinted as the stick diagram's links (link 1 blue,
         link 2 red, link 3 green); the paper's photograph (Fig. 8) shows no colours. -->
    <material name="arm1_mat" rgba="0.20 0.45 0.85 1" specular="0.6" shininess="0.6"/>
    <material name="arm2_mat" rgba="0.85 0.30 0.20 1" specular="0.6" shininess="0.6"/>
    <material name="torso_mat" rgba="0.25 0.65 0.35 1" specular="0.6" shininess="0.6"/>
    <material name="lump_mat" rgba="0.15 0.15 0.15 1"/>
    <material name="alu_mat" rgba="0.78 0.79 0.81 1" specular="0.8" shininess="0.7"/>
    <material name="steel_mat" rgba="0.58 0.60 0.63 1" specular="0.9" shininess="0.8"/>
    <material name="motor_mat" rgba="0.07 0.07 0.08 1" specular="0.4" shininess="0.5"/>
    <material name="gearhead_mat" rgba="0.66 0.67 0.70 1" specular="0.8" shininess="0.7"/>
  </asset>

  <worldbody>
    <!-- Link 1 hangs from the pivot bar's axis (the world origin). -->
    <body name="arm1" childclass="robot">
      <joint name="hook_pivot" damping="0.005"/>
      <inertial pos="0 0 -0.191" mass="0.47" diaginertia="0.00809 0.00809 1e-05"/>
      <site name="hook1_tip" pos="0 0 0" size="0.003"/>
      <!-- Link 1: a plate at y = +17 mm from its hook's shank (35 mm from the hand) to the
           shoulder. -->
      <geom name="arm1_visual" class="plate" pos="0 0.017 -0.165" material="arm1_mat"/>
      <geom name="arm1_boss_hand" class="boss" pos="0 0.017 -0.035" material="arm1_mat"/>
      <geom name="arm1_boss_shoulder" class="boss" pos="0 0.017 -0.295" material="arm1_mat"/>
      <geom name="hook1_visual_shank" class="hook_visual" fromto="0.004 0.017 -0.035 0.014 0.017 0"/>
      <geom name="hook1_visual_1" class="hook_visual" fromto="0.014 0.017 0 0.0129343 0.017 0.00535757"/>
      <geom name="hook1_visual_2" class="hook_visual" fromto="0.0129343 0.017 0.00535757 0.00989949 0.017 0.00989949"/>
      <geom name="hook1_visual_3" class="hook_visual" fromto="0.00989949 0.017 0.00989949 0.00535757 0.017 0.0129343"/>
      <geom name="hook1_visual_4" class="hook_visual" fromto="0.00535757 0.017 0.0129343 0 0.017 0.014"/>
      <geom name="hook1_visual_5" class="hook_visual" fromto="0 0.017 0.014 -0.00535757 0.017 0.0129343"/>
      <geom name="hook1_visual_6" class="hook_visual" fromto="-0.00535757 0.017 0.0129343 -0.00989949 0.017 0.00989949"/>
      <geom name="arm1_collision" class="collision" fromto="0 0 -0.035 0 0 -0.295"/>
      <geom name="hook1" class="hook" fromto="0 -0.02 0.014 0 0.02 0.014"/>
      <body name="joint_lump" pos="0 0 -0.295">
        <!-- m0: motors and gears, a point mass on the shoulder axis. -->
        <inertial pos="0 0 0" mass="0.26" diaginertia="0 0 0"/>
        <site name="shoulder" pos="0 0 0" size="0.003"/>
        <!-- The shoulder shaft through the three links, and the two drives on its axis, one
             each side (coaxial, so they look the same whichever link carries them): gearhead
             next to the link, motor outboard. shoulder1_motor (U3, link 3) on link 1's side
             (+y), shoulder2_motor (U2, link 2) on link 2's side (-y). -->
        <geom name="shoulder_shaft_visual" class="visual" type="cylinder" size="0.005 0.0215" euler="1.5707963267948966 0 0" material="alu_mat"/>
        <geom name="shoulder1_gearhead_visual" class="gearhead" pos="0 0.0355 0"/>
        <geom name="shoulder1_motor_visual" class="motor_housing" pos="0 0.0775 0"/>
        <geom name="shoulder2_gearhead_visual" class="gearhead" pos="0 -0.0355 0"/>
        <geom name="shoulder2_motor_visual" class="motor_housing" pos="0 -0.0775 0"/>
      </body>
      <body name="torso" pos="0 0 -0.295">
        <joint name="shoulder1"/>
        <inertial pos="0 0 -0.149" mass="0.32" diaginertia="0.00293 0.00293 1e-05"/>
        <site name="torso_tip" pos="0 0 -0.328" size="0.003"/>
        <!-- Link 3 (the body): a 20 mm tube between the plates, clamped on the shaft. -->
        <geom name="torso_visual" class="visual" type="cylinder" size="0.010" fromto="0 0 0 0 0 -0.328" material="torso_mat"/>
        <geom name="torso_clamp_visual" class="visual" type="box" size="0.014 0.010 0.014" material="torso_mat"/>
        <geom name="torso_cap_visual" class="visual" type="cylinder" size="0.012 0.004" pos="0 0 -0.324" material="alu_mat"/>
        <geom name="torso_collision" class="collision" size="0.012" fromto="0 0 0 0 0 -0.328"/>
        <body name="arm2" pos="0 0 0">
          <joint name="shoulder2"/>
          <inertial pos="0 0 -0.054" mass="0.38" diaginertia="0.00283 0.00283 1e-05"/>
          <site name="hook2_tip" pos="0 0 -0.295" size="0.003"/>
          <!-- Link 2: a plate at y = -17 mm from the shoulder to its hook's shank. -->
          <geom name="arm2_visual" class="plate" pos="0 -0.017 -0.13" material="arm2_mat"/>
          <geom name="arm2_boss_shoulder" class="boss" pos="0 -0.017 0" material="arm2_mat"/>
          <geom name="arm2_boss_hand" class="boss" pos="0 -0.017 -0.26" material="arm2_mat"/>
          <geom name="hook2_visual_shank" class="hook_visual" fromto="0.004 -0.017 -0.26 0.014 -0.017 -0.295"/>
          <geom name="hook2_visual_1" class="hook_visual" fromto="0.014 -0.017 -0.295 0.0129343 -0.017 -0.300358"/>
          <geom name="hook2_visual_2" class="hook_visual" fromto="0.0129343 -0.017 -0.300358 0.00989949 -0.017 -0.304899"/>
          <geom name="hook2_visual_3" class="hook_visual" fromto="0.00989949 -0.017 -0.304899 0.00535757 -0.017 -0.307934"/>
          <geom name="hook2_visual_4" class="hook_visual" fromto="0.00535757 -0.017 -0.307934 0 -0.017 -0.309"/>
          <geom name="hook2_visual_5" class="hook_visual" fromto="0 -0.017 -0.309 -0.00535757 -0.017 -0.307934"/>
          <geom name="hook2_visual_6" class="hook_visual" fromto="-0.00535757 -0.017 -0.307934 -0.00989949 -0.017 -0.304899"/>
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
