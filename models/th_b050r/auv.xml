<!--
  TH-B050R stand-in hull: a REMUS-100-class torpedo on planar joints (x, y, yaw).
  See README.md for every parameter and its source. The hydrodynamic forces are not MuJoCo's
  (no fluid model: density 0); auvsim/vehicle.py writes them into qfrc_applied each step.
-->
<mujoco model="th_b050r">
  <default>
    <default class="visual">
      <geom contype="0" conaffinity="0" group="2" density="0"/>
    </default>
  </default>

  <worldbody>
    <body name="hull" pos="0 0 0">
      <!-- Planar joints: slides along world x and y (they precede the hinge, so their axes are
           not rotated by yaw), then yaw about z at the centre of mass. -->
      <joint name="surge_x" type="slide" axis="1 0 0" damping="0" armature="0"/>
      <joint name="sway_y" type="slide" axis="0 1 0" damping="0" armature="0"/>
      <joint name="yaw" type="hinge" axis="0 0 1" damping="0" armature="0"/>
      <!-- m = (4/3) pi rho a b^2 (neutral buoyancy), Iz = m (a^2 + b^2) / 5; CoM on the yaw axis
           so the joint-space mass matrix is the constant diag(m, m, Iz). -->
      <inertial pos="0 0 0" mass="31.0310" diaginertia="0.1120 4.0276 4.0276"/>
      <geom name="hull_shell" class="visual" type="ellipsoid" size="0.8 0.095 0.095"
            rgba="0.95 0.75 0.1 1"/>
      <geom name="nose_band" class="visual" type="cylinder" size="0.0955 0.02" pos="0.55 0 0"
            euler="0 90 0" rgba="0.15 0.15 0.15 1"/>
      <geom name="rudder_fin" class="visual" type="box" size="0.035 0.004 0.0475"
            pos="-0.72 0 0.14" rgba="0.2 0.2 0.2 1"/>
      <geom name="rudder_fin_lower" class="visual" type="box" size="0.035 0.004 0.0475"
            pos="-0.72 0 -0.14" rgba="0.2 0.2 0.2 1"/>
      <geom name="propeller_disk" class="visual" type="cylinder" size="0.07 0.005"
            pos="-0.81 0 0" euler="0 90 0" rgba="0.3 0.3 0.3 0.8"/>
      <site name="hull_centre" pos="0 0 0" size="0.02"/>
      <site name="nose" pos="0.8 0 0" size="0.01"/>
      <site name="rudder" pos="-0.8 0 0" size="0.015"/>
      <site name="propeller" pos="-0.82 0 0" size="0.015"/>
      <site name="dvl" pos="0 0 -0.095" size="0.01"/>
    </body>
  </worldbody>

  <!-- The actuators carry the command and its first-order servo lag (exact discretisation);
       their joint-space force is zero (gain 0) because the forces they cause, rudder lift and
       drag and propeller thrust, depend on the water-relative flow and are computed in
       auvsim/vehicle.py. ctrl/act of "rudder" is the rudder angle [rad] (limit 30 deg), of
       "propeller" the shaft speed [rpm] (limit 1525 rpm). -->
  <actuator>
    <general name="rudder" joint="yaw" dyntype="filterexact" dynprm="0.1" gaintype="fixed"
             gainprm="0" biastype="none" ctrllimited="true" ctrlrange="-0.523599 0.523599"
             actlimited="true" actrange="-0.523599 0.523599"/>
    <general name="propeller" joint="surge_x" dyntype="filterexact" dynprm="1.0"
             gaintype="fixed" gainprm="0" biastype="none" ctrllimited="true"
             ctrlrange="-1525 1525" actlimited="true" actrange="-1525 1525"/>
  </actuator>

  <sensor>
    <framepos name="hull_pos" objtype="site" objname="hull_centre"/>
    <velocimeter name="hull_vel" site="dvl"/>
    <gyro name="hull_gyro" site="hull_centre"/>
    <actuatorpos name="rudder_angle" actuator="rudder"/>
  </sensor>
</mujoco>
