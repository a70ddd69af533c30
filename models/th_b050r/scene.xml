<!-- Scene for the TH-B050R stand-in: open water, no gravity (neutral buoyancy, planar model),
     no MuJoCo fluid model (density 0, viscosity 0): the hydrodynamics are auvsim's.
     Collision and the constraint solver are switched off: no geom collides (contype 0) and no
     joint is limited, so they would only cost time (about a fifth of mj_step). -->
<mujoco model="th_b050r_scene">
  <include file="auv.xml"/>
  <option timestep="0.01" integrator="Euler" gravity="0 0 0" density="0" viscosity="0"
          wind="0 0 0">
    <flag contact="disable" constraint="disable"/>
  </option>
  <visual>
    <global offwidth="1280" offheight="720"/>
  </visual>
  <asset>
    <texture name="seabed" type="2d" builtin="checker" rgb1="0.1 0.25 0.35"
             rgb2="0.12 0.3 0.4" width="256" height="256"/>
    <material name="seabed" texture="seabed" texrepeat="50 50"/>
  </asset>
  <worldbody>
    <light name="sun" pos="0 0 30" dir="0 0 -1" directional="true"/>
    <geom name="seabed" type="plane" size="500 500 0.1" pos="0 0 -5" material="seabed"
          contype="0" conaffinity="0"/>
  </worldbody>
</mujoco>
