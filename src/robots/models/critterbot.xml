<!--
  The Critterbot (Sutton et al. 2011, "Horde", section 5) in its pen.

  The chassis moves in the floor's plane only (slide x, slide y, hinge z):
  the floor carries the robot, so height, pitch and roll never change and
  need no contact with the floor. src/robots/critterbot.cc drives these three
  joints with forces from the three omni-wheels (motor model, rolling
  resistance per floor type) through qfrc_applied; MuJoCo integrates the
  chassis and resolves its contacts with the walls, the lamp and the
  charging station. The sites below are where the sensors sit and the
  direction (site z axis) they look; critterbot.cc reads them from here.

  Units: metres, kilograms, seconds; the magnetic field is in microtesla
  (about Edmonton's: 13 uT horizontal toward +y, "north", 56 uT downward).
  Every robot geom is in group 3, which the sensor rays do not see.
-->
<mujoco model="critterbot">
  <compiler angle="degree" inertiafromgeom="false"/>
  <!-- 5 ms: 6, 20 or 100 physics steps per 30 ms, 100 ms or 500 ms action. -->
  <option timestep="0.005" integrator="Euler" gravity="0 0 -9.81" magnetic="0 13 -56"/>

  <asset>
    <material name="floor" rgba="0.55 0.45 0.35 1"/>
    <material name="wall" rgba="0.85 0.82 0.75 1"/>
    <material name="lamp" rgba="1 0.95 0.4 1"/>
    <material name="station" rgba="0.25 0.3 0.6 1"/>
    <material name="beacon" rgba="0.9 0.1 0.1 1"/>
    <material name="shell" rgba="0.2 0.55 0.3 1"/>
    <material name="tail" rgba="0.15 0.45 0.25 1"/>
    <material name="eye" rgba="0.05 0.05 0.05 1"/>
    <material name="wheel" rgba="0.1 0.1 0.1 1"/>
  </asset>

  <default>
    <geom contype="1" conaffinity="1" condim="3" friction="0.4 0.005 0.0001"/>
    <default class="robot">
      <geom group="3"/>
      <site group="3" size="0.01"/>
    </default>
    <default class="visual">
      <geom group="3" contype="0" conaffinity="0"/>
    </default>
  </default>

  <worldbody>
    <!-- The pen: 2.5 m x 2.5 m inside, origin at its centre. -->
    <geom name="floor" type="plane" size="1.5 1.5 0.1" material="floor" contype="0" conaffinity="0"/>
    <geom name="wall_north" type="box" pos="0 1.275 0.15" size="1.3 0.025 0.15" material="wall"/>
    <geom name="wall_south" type="box" pos="0 -1.275 0.15" size="1.3 0.025 0.15" material="wall"/>
    <geom name="wall_east" type="box" pos="1.275 0 0.15" size="0.025 1.25 0.15" material="wall"/>
    <geom name="wall_west" type="box" pos="-1.275 0 0.15" size="0.025 1.25 0.15" material="wall"/>

    <!-- The bright lamp at nearly floor level, against the south wall. -->
    <geom name="lamp" type="sphere" pos="-0.5 -1.18 0.12" size="0.06" material="lamp"/>

    <!-- The charging station against the north wall; its IR beacon on the
         front face looks into the pen (-y). -->
    <geom name="station" type="box" pos="0.6 1.17 0.06" size="0.16 0.08 0.06" material="station"/>
    <geom name="beacon" type="sphere" pos="0.6 1.09 0.09" size="0.015" material="beacon"
          contype="0" conaffinity="0"/>
    <site name="beacon" pos="0.6 1.09 0.09" zaxis="0 -1 0" size="0.01"/>

    <camera name="overview" pos="-2.55 0 2.75" xyaxes="0 -1 0 0.73 0 0.68" fovy="52"/>

    <!-- The robot: x forward (the 'eyes'), y left, z up. -->
    <!-- The armatures are the three wheels' inertia (J_w = 2e-4 kg m^2 at
         r = 0.035 m, R = 0.2 m) seen by the chassis: 1.5 J_w / r^2 on each
         slide, 3 J_w R^2 / r^2 on the yaw. -->
    <body name="chassis" childclass="robot">
      <joint name="slide_x" type="slide" axis="1 0 0" armature="0.245"/>
      <joint name="slide_y" type="slide" axis="0 1 0" armature="0.245"/>
      <joint name="yaw" type="hinge" axis="0 0 1" armature="0.0196"/>
      <inertial pos="0 0 0.08" mass="4" diaginertia="0.07 0.07 0.125"/>

      <!-- The comma-shaped shell: a disc with a tail at the back right. -->
      <geom name="shell" type="cylinder" pos="0 0 0.08" size="0.22 0.06" material="shell"/>
      <geom name="tail" type="capsule" fromto="-0.14 -0.12 0.08 -0.26 -0.12 0.08" size="0.05"
            material="tail"/>
      <geom name="eye_left" class="visual" type="sphere" pos="0.19 0.06 0.15" size="0.025"
            material="eye"/>
      <geom name="eye_right" class="visual" type="sphere" pos="0.19 -0.06 0.15" size="0.025"
            material="eye"/>

      <!-- Omni-wheels at 60, 180 and 300 degrees, 0.2 m from the centre,
           radius 0.035 m; a positive wheel velocity pushes the robot
           counter-clockwise (the site z axis is the rolling direction). -->
      <site name="wheel0" pos="0.1 0.1732 0.035" zaxis="-0.866 0.5 0"/>
      <site name="wheel1" pos="-0.2 0 0.035" zaxis="0 -1 0"/>
      <site name="wheel2" pos="0.1 -0.1732 0.035" zaxis="0.866 0.5 0"/>
      <geom name="wheel0" class="visual" type="cylinder" pos="0.1 0.1732 0.035"
            zaxis="0.5 0.866 0" size="0.035 0.012" material="wheel"/>
      <geom name="wheel1" class="visual" type="cylinder" pos="-0.2 0 0.035" zaxis="-1 0 0"
            size="0.035 0.012" material="wheel"/>
      <geom name="wheel2" class="visual" type="cylinder" pos="0.1 -0.1732 0.035"
            zaxis="0.5 -0.866 0" size="0.035 0.012" material="wheel"/>

      <!-- Ten IR proximity sensors on the rim (z axis = where each looks):
           ir0 between the eyes, ir1-ir4 round the left side, ir5-ir7 round
           the right side, ir8 at the tip of the tail, ir9 on its side. -->
      <site name="ir0" pos="0.22 0 0.08" zaxis="1 0 0"/>
      <site name="ir1" pos="0.178 0.1293 0.08" zaxis="0.809 0.5878 0"/>
      <site name="ir2" pos="0.068 0.2092 0.08" zaxis="0.309 0.9511 0"/>
      <site name="ir3" pos="-0.068 0.2092 0.08" zaxis="-0.309 0.9511 0"/>
      <site name="ir4" pos="-0.178 0.1293 0.08" zaxis="-0.809 0.5878 0"/>
      <site name="ir5" pos="0.178 -0.1293 0.08" zaxis="0.809 -0.5878 0"/>
      <site name="ir6" pos="0.068 -0.2092 0.08" zaxis="0.309 -0.9511 0"/>
      <site name="ir7" pos="-0.068 -0.2092 0.08" zaxis="-0.309 -0.9511 0"/>
      <site name="ir8" pos="-0.31 -0.12 0.08" zaxis="-1 0 0"/>
      <site name="ir9" pos="-0.24 -0.17 0.08" zaxis="0 -1 0"/>

      <!-- Four directional light sensors on the top deck: front, right,
           back, left; the thermal sensor and the beacon receiver face
           forward. -->
      <site name="light0" pos="0.15 0 0.145" zaxis="1 0 0"/>
      <site name="light1" pos="0 -0.15 0.145" zaxis="0 -1 0"/>
      <site name="light2" pos="-0.15 0 0.145" zaxis="-1 0 0"/>
      <site name="light3" pos="0 0.15 0.145" zaxis="0 1 0"/>
      <site name="thermal0" pos="0.17 0.03 0.145" zaxis="1 0 0"/>
      <site name="beacon_rx" pos="0.17 -0.03 0.145" zaxis="1 0 0"/>

      <site name="imu" pos="0 0 0.08"/>
    </body>
  </worldbody>

  <sensor>
    <accelerometer name="accel" site="imu"/>
  </sensor>
</mujoco>
