<!-- The Dynamixel robot of Rafiee's thesis (section 4.1, chapter 6) and the
     AAMAS 2019 paper (section 4): two AX-12 servos joined by frames. Servo 0
     sits on a fixed stand; its horn carries a frame, servo 1, servo 1's frame
     and a 200 g weight, so the load it feels depends on its angle (gravity)
     and on its motion (friction, damping). Angle 0 is the arm horizontal,
     1.5 rad almost vertical (the paper's two limits). Servo 1 holds its own
     angle and carries the weight.

     Masses: an AX-12 is 55 g, a frame about 10 g. Gains: the AX-12's
     position loop reaches its stall torque (1.5 N m) about 0.1 rad from the
     goal, so kp = 15 N m/rad; the gearbox's friction and back-EMF damping
     are the joints' frictionloss and damping; its reflected rotor inertia
     the armature. Nothing collides: the arm stays clear of the table. -->
<mujoco model="dynamixel">
  <compiler angle="radian" inertiafromgeom="true"/>
  <option timestep="0.005" integrator="implicit" gravity="0 0 -9.81"/>

  <visual>
    <global offwidth="640" offheight="480"/>
  </visual>

  <default>
    <geom contype="0" conaffinity="0" group="3"/>
    <joint type="hinge" axis="0 -1 0" damping="0.3" armature="0.002" frictionloss="0.02"
           limited="true"/>
  </default>

  <worldbody>
    <geom name="table" type="plane" size="0.6 0.6 0.01" rgba="0.62 0.52 0.40 1" group="0"/>
    <body name="view_target" pos="0.07 0 0.13"/>
    <camera name="overview" mode="targetbody" target="view_target" pos="0.26 -0.36 0.24" fovy="50"/>

    <!-- The stand and servo 0's housing (fixed). -->
    <body name="base" pos="0 0 0">
      <geom name="stand" type="box" pos="0 0.045 0.05" size="0.03 0.012 0.05" rgba="0.25 0.25 0.28 1"/>
      <geom name="servo0_case" type="box" pos="0 0.02 0.12" size="0.02 0.016 0.025" rgba="0.12 0.12 0.12 1"/>

      <!-- Servo 0's horn: its axis is horizontal (world -y, so a positive
           angle lifts the arm), 12 cm above the table. -->
      <body name="link0" pos="0 0 0.12">
        <joint name="servo0" range="-0.5 2.0"/>
        <geom name="frame0" type="box" pos="0.032 0 0" size="0.032 0.02 0.003" mass="0.010"
              rgba="0.7 0.7 0.72 1"/>
        <geom name="servo1_case" type="box" pos="0.065 0 0" size="0.02 0.016 0.025" mass="0.055"
              rgba="0.12 0.12 0.12 1"/>

        <body name="link1" pos="0.065 0 0">
          <joint name="servo1" range="-2.0 2.0"/>
          <geom name="frame1" type="box" pos="0.03 0 0" size="0.03 0.02 0.003" mass="0.010"
                rgba="0.7 0.7 0.72 1"/>
          <geom name="weight" type="cylinder" pos="0.06 0 0" size="0.02 0.025" zaxis="0 1 0"
                mass="0.200" rgba="0.75 0.18 0.12 1"/>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <position name="servo0" joint="servo0" kp="15" ctrllimited="true" ctrlrange="-0.5 2.0"
              forcelimited="true" forcerange="-1.5 1.5"/>
    <position name="servo1" joint="servo1" kp="15" ctrllimited="true" ctrlrange="-2.0 2.0"
              forcelimited="true" forcerange="-1.5 1.5"/>
  </actuator>
</mujoco>
