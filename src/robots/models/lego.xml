<!-- The Lego Mindstorms light seeker of the paper ("Reinforcement Learning in
     a Noisy Environment: Light-seeking Robot", section 4 and figure 1): an
     RCX brick on two motor-driven wheels with a rear skid, one light sensor
     at the top of the front looking straight ahead, and a front bumper whose
     two halves are the touch sensors. The lamp stands at floor level at the
     origin and shines along +x into the half-space in front of it; the
     robot starts 1.1 m in front of it, facing it.

     The room: a 3 m x 2 m floor (an office's), walls round it, two boxes
     (a waste bin and a shelf's end) off the lamp's axis. Everything of the
     robot is in geom group 3, which the light sensor's occlusion rays and
     horde's ray casts ignore. -->
<mujoco model="lego">
  <compiler angle="radian" inertiafromgeom="true"/>
  <option timestep="0.01" integrator="implicit" gravity="0 0 -9.81"/>

  <visual>
    <global offwidth="640" offheight="480"/>
  </visual>

  <default>
    <geom friction="1 0.005 0.0001"/>
    <!-- Who collides with whom (contype/conaffinity bits): 1 the floor, 2
         the walls, boxes and lamp. The wheels and the skid meet both, the
         robot's body only the walls (it never sits on the floor), so that
         each physics step checks only the pairs that can touch. -->
    <default class="wall">
      <geom type="box" rgba="0.85 0.83 0.78 1" contype="2" conaffinity="2"/>
    </default>
    <default class="robot">
      <geom group="3" contype="2" conaffinity="2"/>
    </default>
    <default class="rolling">
      <geom group="3" contype="3" conaffinity="3"/>
    </default>
  </default>

  <worldbody>
    <geom name="floor" type="plane" size="1.8 1.3 0.01" pos="1.0 0 0" rgba="0.55 0.50 0.45 1"
          contype="1" conaffinity="1"/>
    <body name="view_target" pos="0.55 0 0"/>
    <camera name="overview" mode="targetbody" target="view_target" pos="2.05 -0.35 0.75" fovy="55"/>

    <!-- Walls: x from -0.5 to 2.5, y from -1 to 1. -->
    <geom name="wall_back" class="wall" pos="-0.52 0 0.15" size="0.02 1.04 0.15"/>
    <geom name="wall_front" class="wall" pos="2.52 0 0.15" size="0.02 1.04 0.15"/>
    <geom name="wall_left" class="wall" pos="1.0 1.02 0.15" size="1.5 0.02 0.15"/>
    <geom name="wall_right" class="wall" pos="1.0 -1.02 0.15" size="1.5 0.02 0.15"/>
    <geom name="bin" class="wall" pos="0.9 0.7 0.15" size="0.12 0.12 0.15" rgba="0.20 0.35 0.60 1"/>
    <geom name="shelf" class="wall" pos="1.6 -0.75 0.2" size="0.25 0.12 0.2" rgba="0.55 0.35 0.20 1"/>

    <!-- The lamp: a housing with its lens at x = 0, the light 7.5 cm up, level
         with the robot's light sensor. -->
    <body name="lamp" pos="0 0 0">
      <geom name="lamp_housing" class="wall" pos="-0.04 0 0.06" size="0.04 0.06 0.06"
            rgba="0.15 0.15 0.15 1"/>
      <geom name="lamp_lens" type="box" pos="0.002 0 0.075" size="0.002 0.045 0.04"
            rgba="1.0 0.95 0.55 1" contype="0" conaffinity="0"/>
      <site name="lamp_light" pos="0 0 0.075" size="0.005"/>
    </body>

    <!-- The robot: its origin is midway between the wheels on the floor,
         x forward. Wheels 43.2 mm across (the RIS's), 10 cm apart, as
         flat ellipsoids: one contact point each, so that equal speeds
         drive straight. The brick sits behind the axle, so that the robot
         rests on its skid and does not tip forward when it brakes. -->
    <body name="robot" pos="1.1 0 0" euler="0 0 3.14159265358979">
      <freejoint name="robot"/>
      <geom name="rcx" class="robot" type="box" pos="-0.03 0 0.05" size="0.065 0.04 0.02" mass="0.28"
            rgba="0.95 0.80 0.10 1"/>
      <geom name="chassis" class="robot" type="box" pos="-0.01 0 0.025" size="0.075 0.035 0.006"
            mass="0.06" rgba="0.40 0.40 0.42 1"/>
      <geom name="light_sensor_case" class="robot" type="box" pos="0.07 0 0.075" size="0.012 0.012 0.008"
            mass="0.01" rgba="0.20 0.20 0.22 1"/>
      <site name="light_sensor" pos="0.08 0 0.075" size="0.004"/>
      <geom name="bumper_left" class="robot" type="box" pos="0.081 0.025 0.03" size="0.005 0.025 0.012"
            mass="0.005" rgba="0.85 0.10 0.10 1"/>
      <geom name="bumper_right" class="robot" type="box" pos="0.081 -0.025 0.03" size="0.005 0.025 0.012"
            mass="0.005" rgba="0.10 0.10 0.85 1"/>
      <geom name="skid" class="rolling" type="sphere" pos="-0.075 0 0.008" size="0.008" mass="0.005"
            condim="1" priority="1" friction="0 0 0" rgba="0.3 0.3 0.3 1"/>
      <body name="wheel_left" pos="0 0.05 0.0216">
        <joint name="wheel_left" type="hinge" axis="0 1 0" armature="0.0001" damping="0.0001"/>
        <geom name="wheel_left" class="rolling" type="ellipsoid" size="0.0216 0.007 0.0216"
              mass="0.02" rgba="0.1 0.1 0.1 1"/>
      </body>
      <body name="wheel_right" pos="0 -0.05 0.0216">
        <joint name="wheel_right" type="hinge" axis="0 1 0" armature="0.0001" damping="0.0001"/>
        <geom name="wheel_right" class="rolling" type="ellipsoid" size="0.0216 0.007 0.0216"
              mass="0.02" rgba="0.1 0.1 0.1 1"/>
      </body>
    </body>
  </worldbody>

  <actuator>
    <!-- The RIS motors' speed loop; the start-up and braking lag is applied
         to ctrl by lego.cc. -->
    <velocity name="wheel_left" joint="wheel_left" kv="0.05" forcelimited="true" forcerange="-0.1 0.1"/>
    <velocity name="wheel_right" joint="wheel_right" kv="0.05" forcelimited="true" forcerange="-0.1 0.1"/>
  </actuator>
</mujoco>
