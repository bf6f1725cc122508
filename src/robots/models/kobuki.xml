<!--
  The Kobuki of Rafiee's thesis (chapters 4.2, 7, 8) and Rafiee et al. 2019:
  a differential-drive base carrying a netbook and a forward camera, in a
  wooden pen with coloured obstacles and a charging (docking) station against
  the +x wall. docs/robots/kobuki.md describes what is modelled and why.

  Frames: the pen's origin is its centre on the floor, +x towards the dock,
  +z up. Inside the pen: x in [-1.5, 1.5] m, y in [-1.2, 1.2] m.

  The base is a planar chassis (slide x, slide y, hinge yaw) driven by three
  velocity actuators whose targets src/robots/kobuki.cc sets every physics
  step from the wheel command and the heading: the wheels do not touch the
  floor in the simulation, only the chassis cylinder touches the arena.
  Every robot geom is in group 3, which the ray casts of the camera and the
  dock receivers do not see.

  Contacts: arena geoms have contype 1 / conaffinity 0 and the chassis
  contype 0 / conaffinity 1, so only chassis-arena pairs are ever tested.
-->
<mujoco model="kobuki">
  <compiler angle="degree"/>
  <!-- 5 ms: 20 physics steps per 100 ms control step, and 4 per 20 ms
       (50 Hz) sample of the bumpers and dock receivers. -->
  <option timestep="0.005" gravity="0 0 -9.81"/>

  <default>
    <default class="arena">
      <geom contype="1" conaffinity="0" group="0" friction="0.6 0.005 0.0001"/>
      <default class="wood">
        <geom type="box" rgba="0.72 0.54 0.33 1"/>
      </default>
    </default>
    <default class="robot">
      <geom contype="0" conaffinity="0" group="3"/>
      <site group="3" size="0.01"/>
    </default>
  </default>

  <worldbody>
    <!-- The floor only holds the picture and the camera's view: the planar
         chassis needs no floor contact. -->
    <geom name="floor" type="plane" size="2.2 2.2 0.1" rgba="0.52 0.52 0.54 1"
          contype="0" conaffinity="0"/>

    <!-- The wooden pen: walls 0.45 m high and 5 cm thick, inner faces at
         x = +-1.5 and y = +-1.2. -->
    <geom name="wall_east" class="wood" pos="1.525 0 0.225" size="0.025 1.25 0.225"/>
    <geom name="wall_west" class="wood" pos="-1.525 0 0.225" size="0.025 1.25 0.225"/>
    <geom name="wall_north" class="wood" pos="0 1.225 0.225" size="1.55 0.025 0.225"/>
    <geom name="wall_south" class="wood" pos="0 -1.225 0.225" size="1.55 0.025 0.225"/>

    <!-- Obstacles of several colours, kept off the line from the pen's centre
         to the dock (|y| >= 0.55 there) so the default start sees the
         station. -->
    <geom name="red_box" class="arena" type="box" pos="0.7 0.65 0.125" size="0.1 0.1 0.125"
          rgba="0.85 0.1 0.1 1"/>
    <geom name="green_cylinder" class="arena" type="cylinder" pos="-0.7 0.6 0.15"
          size="0.1 0.15" rgba="0.1 0.7 0.2 1"/>
    <geom name="blue_box" class="arena" type="box" pos="-0.6 -0.65 0.15" size="0.12 0.08 0.15"
          euler="0 0 30" rgba="0.1 0.25 0.85 1"/>
    <geom name="yellow_cylinder" class="arena" type="cylinder" pos="0.55 -0.7 0.125"
          size="0.08 0.125" rgba="0.92 0.82 0.1 1"/>
    <geom name="red_cylinder" class="arena" type="cylinder" pos="-1.05 -0.1 0.11"
          size="0.07 0.11" rgba="0.85 0.1 0.1 1"/>

    <!-- The charging station against the east wall, facing -x. Its IR
         emitters sit behind the dark window; the site's x axis is the
         station's outward normal. -->
    <body name="dock" pos="1.43 0 0">
      <geom name="dock_base" class="arena" type="box" pos="0 0 0.065" size="0.07 0.17 0.065"
            rgba="0.35 0.35 0.38 1"/>
      <geom name="dock_window" class="arena" type="box" pos="-0.072 0 0.07"
            size="0.003 0.05 0.018" rgba="0.25 0.05 0.05 1"/>
      <site name="dock_emitter" pos="-0.075 0 0.07" euler="0 0 180" size="0.01" group="3"/>
    </body>

    <!-- The robot: Kobuki base (0.352 m diameter, wheels 76 mm, wheel base
         230 mm), a plate with the netbook, and the Astra camera on top.
         Mass and inertia are the loaded robot's (base 2.35 kg + netbook and
         camera), not the geoms'. -->
    <body name="kobuki" pos="0 0 0" childclass="robot">
      <joint name="x" type="slide" axis="1 0 0"/>
      <joint name="y" type="slide" axis="0 1 0"/>
      <joint name="yaw" type="hinge" axis="0 0 1"/>
      <inertial pos="0 0 0.1" mass="4" diaginertia="0.045 0.045 0.05"/>

      <!-- The one geom that collides: the base's cylinder, bumpers included. -->
      <geom name="chassis" type="cylinder" size="0.176 0.045" pos="0 0 0.055"
            rgba="0.12 0.12 0.14 1" contype="0" conaffinity="1"/>
      <geom name="bumper_band" type="cylinder" size="0.177 0.012" pos="0 0 0.05"
            rgba="0.3 0.3 0.32 1"/>
      <geom name="top_plate" type="cylinder" size="0.165 0.004" pos="0 0 0.104"
            rgba="0.6 0.6 0.62 1"/>
      <geom name="wheel_left" type="cylinder" size="0.038 0.011" pos="0 0.115 0.038"
            zaxis="0 1 0" rgba="0.05 0.05 0.05 1"/>
      <geom name="wheel_right" type="cylinder" size="0.038 0.011" pos="0 -0.115 0.038"
            zaxis="0 1 0" rgba="0.05 0.05 0.05 1"/>
      <geom name="caster_front" type="sphere" size="0.012" pos="0.14 0 0.012"
            rgba="0.7 0.7 0.7 1"/>
      <geom name="caster_back" type="sphere" size="0.012" pos="-0.14 0 0.012"
            rgba="0.7 0.7 0.7 1"/>
      <geom name="post_left" type="box" size="0.008 0.008 0.045" pos="-0.02 0.1 0.153"
            rgba="0.7 0.7 0.7 1"/>
      <geom name="post_right" type="box" size="0.008 0.008 0.045" pos="-0.02 -0.1 0.153"
            rgba="0.7 0.7 0.7 1"/>
      <geom name="netbook" type="box" size="0.11 0.135 0.012" pos="-0.03 0 0.21"
            rgba="0.15 0.2 0.35 1"/>
      <geom name="astra" type="box" size="0.02 0.085 0.02" pos="0.08 0 0.262"
            rgba="0.05 0.05 0.05 1"/>

      <!-- The Orbbec Astra: 26 cm up, tilted 10 degrees down, 49.5 degrees
           vertical field of view (about 63 degrees horizontal at 4:3). It
           looks along +x: its right is -y, its up is +z tilted forward. -->
      <camera name="camera" pos="0.105 0 0.262" xyaxes="0 -1 0 0.1736 0 0.9848" fovy="49.5"/>

      <!-- The three dock IR receivers on the front of the bumper, 7 cm up
           (the emitter's height); each site's x axis is where it points:
           forward-left (+60 deg), forward, forward-right (-60 deg). -->
      <site name="ir_left" pos="0.1167 0.1167 0.07" euler="0 0 60"/>
      <site name="ir_centre" pos="0.165 0 0.07"/>
      <site name="ir_right" pos="0.1167 -0.1167 0.07" euler="0 0 -60"/>
    </body>

    <camera name="overview" pos="-1.9 -2.9 3.1" xyaxes="0.8407 -0.5415 0 0.3585 0.5566 0.7494"
            fovy="45"/>
  </worldbody>

  <!-- Velocity servos on the chassis: kv = mass / 0.1 s (and inertia / 0.1 s),
       so a command is followed with a 0.1 s time constant; the force limits
       stand for the wheels' traction (about 0.5 m g). -->
  <actuator>
    <velocity name="vx" joint="x" kv="40" forcelimited="true" forcerange="-20 20"/>
    <velocity name="vy" joint="y" kv="40" forcelimited="true" forcerange="-20 20"/>
    <velocity name="wz" joint="yaw" kv="0.5" forcelimited="true" forcerange="-2 2"/>
  </actuator>
</mujoco>
