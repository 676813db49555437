<!--
  Diesel engine shaft with the variable-inertia flywheel (VIF) of Mahto & Mahato (Mechanika 2024),
  at the paper preset (Table 2). vif_mujoco/model.py loads this file with mujoco.MjSpec and
  rewrites every number from vif_mujoco.params / inertia / springs, so this file is the paper
  preset and the layout; the derivation of each value is in models/README.md.

  Frames: the shaft axis is world z; the flywheel turns in the xy plane; slider 1 lies along the
  flywheel's +x axis (angle theta = qpos of "shaft"), slider 2 along -x. Gravity, when switched on
  (sim.gravity), points along world -y (horizontal shaft). Each slider joint's qpos is the
  slider-centre radius r [m]. Geoms are visual only: the dynamics come from the explicit
  <inertial> elements, the tendons, the joints and the actuators.
-->
<mujoco model="vif_engine">
  <!-- fusestatic: the welded parts below stay separate bodies here (each with its own paper
       inertia) and are fused into their parent by the compiler, which sums their inertias
       exactly; the compiled model is then about 25 % faster to step. -->
  <compiler angle="radian" autolimits="true" fusestatic="true"/>

  <!-- RK4 keeps joint damping explicit, so this is the same ODE as vif_mujoco/ode.py.
       timestep = sim.timestep (not from the paper); gravity off (the paper has none). -->
  <option timestep="0.001" integrator="RK4" gravity="0 0 0">
    <!-- Nothing collides (every geom is visual); energy is computed for the energy balance;
         a diverging run must surface as non-finite state, not be silently reset. -->
    <flag contact="disable" energy="enable" autoreset="disable"/>
  </option>

  <visual>
    <!-- Off-screen buffer for 1920x1080 renders. -->
    <global offwidth="1920" offheight="1080"/>
    <quality shadowsize="4096"/>
    <headlight ambient="0.35 0.35 0.35" diffuse="0.5 0.5 0.5"/>
  </visual>

  <statistic center="0 0 0" extent="0.6"/>

  <default>
    <default class="vif">
      <geom contype="0" conaffinity="0" group="2"/>
      <default class="steel_part">
        <geom material="steel"/>
      </default>
      <default class="ring">
        <geom type="mesh" material="steel"/>
      </default>
      <default class="rod">
        <!-- Rods lie along their body's x axis. -->
        <geom type="cylinder" material="steel" zaxis="1 0 0"/>
      </default>
      <default class="face_cover">
        <!-- Group 3 (hidden by default) and translucent, so the sliders stay visible. -->
        <geom type="cylinder" material="cover" group="3"/>
      </default>
      <default class="shaft">
        <!-- C_F = 0.097 N m s/rad, viscous friction on the shaft (Table 2). -->
        <joint type="hinge" axis="0 0 1" damping="0.097"/>
      </default>
      <default class="slider">
        <!-- r in [r_min, r_max] = [r_iro + l_s/2, R_ori - l_s/2] = [0.035, 0.175] m (Table 2).
             R_sfrtn = 323 N s/m, sliding friction (Table 2).
             ref = r_min: qpos is the slider-centre radius r (the body sits at r_min at qpos0).
             Padded stops (K_pad, R_pad not in the paper; vif_mujoco.params.Stops):
             solreflimit = (-K_pad/m_s, -R_pad/m_s) in the direct format and a constant
             impedance d = 0.0001 (mjMINIMP), which makes the limit force
             K_pad*p + R_pad*p' (p = penetration) up to 1e-4 of the other forces. -->
        <joint type="slide" axis="1 0 0" range="0.035 0.175" ref="0.035" damping="323"
               solreflimit="-1501815.92915211 -1727.08831852493"
               solimplimit="0.0001 0.0001 0.001 0.5 2"/>
        <geom type="mesh" mesh="slider" material="slider" zaxis="1 0 0"/>
        <site size="0.006" rgba="1 1 1 1" group="2"/>
      </default>
      <default class="spring">
        <!-- k_s = 57996 N/m (Table 2); natural length sqrt(R_i^2 + r_min^2) (Eq. 9). -->
        <tendon stiffness="57996" springlength="0.193196790863617" width="0.003"
                material="spring"/>
      </default>
      <default class="anchor">
        <site size="0.006" rgba="0.2 0.5 0.9 1" group="2"/>
      </default>
      <default class="throttle">
        <!-- Eq. 11: K_stvs = 344 N/m, R_tvs = 10.22 N s/m (Table 2); qpos is x_tvs [m]. -->
        <joint type="slide" axis="1 0 0" stiffness="344" springref="0" damping="10.22"/>
        <geom material="throttle"/>
      </default>
    </default>
  </default>

  <asset>
    <texture name="grid" type="2d" builtin="checker" width="512" height="512"
             rgb1="0.25 0.27 0.3" rgb2="0.3 0.32 0.35"/>
    <material name="floor" texture="grid" texrepeat="8 8" reflectance="0.05"/>
    <material name="steel" rgba="0.62 0.64 0.68 1" specular="0.6" shininess="0.6"/>
    <material name="engine" rgba="0.22 0.24 0.28 1" specular="0.3"/>
    <material name="cover" rgba="0.62 0.64 0.68 0.15"/>
    <!-- Saturated and unique: render measurements find the sliders by this colour. -->
    <material name="slider" rgba="0.95 0.05 0.05 1" specular="0.2"/>
    <material name="spring" rgba="0.15 0.45 0.95 1"/>
    <material name="throttle" rgba="0.95 0.7 0.1 1"/>
    <!-- Hollow cylinders as square-section tori: major radius 1 and minor radius rho, scaled so
         that the inner and outer radii and the axial length are the part's (models/README.md).
         Outer ring: R_ori = 0.19, R_oro = 0.2, b = 0.1 m (Table 2). -->
    <mesh name="outer_ring" builtin="supertorus" params="96 0.0256410256410256 0.08 1"
          scale="0.195 0.195 1.95"/>
    <!-- Inner ring: r_iri = 0.015, r_iro = 0.02, b = 0.1 m (Table 2). -->
    <mesh name="inner_ring" builtin="supertorus" params="48 0.142857142857143 0.08 1"
          scale="0.0175 0.0175 0.35"/>
    <!-- Slider: d_si = 0.03, d_so = 0.09, l_s = 0.03 m (Table 2). -->
    <mesh name="slider" builtin="supertorus" params="48 0.5 0.08 1" scale="0.03 0.03 0.03"/>
  </asset>

  <worldbody>
    <light name="key" pos="0.6 0.9 1.5" dir="-0.35 -0.5 -0.8" diffuse="0.7 0.7 0.7"
           castshadow="true"/>
    <geom name="floor" type="plane" size="2 2 0.05" pos="0 -0.45 0" xyaxes="1 0 0 0 0 -1"
          material="floor" contype="0" conaffinity="0"/>
    <geom name="engine_block" type="box" size="0.25 0.22 0.15" pos="0 -0.08 -0.42"
          material="engine" contype="0" conaffinity="0"/>
    <camera name="world" pos="0.75 0.45 0.85"
            xyaxes="0.749837860 0 -0.661621639 -0.244114580 0.929443680 -0.276663200"/>

    <!-- Engine crankshaft and everything keyed to it. -->
    <body name="engine">
      <!-- J_DE = 71.8 kg m^2 (Table 2) about the shaft axis; mass and transverse inertia are not
           in the paper and do not act (the hinge fixes the axis). -->
      <inertial pos="0 0 0" mass="1" diaginertia="35.9 35.9 71.8"/>
      <joint name="shaft" class="shaft"/>
      <geom name="shaft" class="steel_part" type="cylinder" size="0.015 0.18" pos="0 0 -0.12"/>

      <!-- fuse="false": kept as a body (the corotating camera's frame, the render's root). -->
      <body name="flywheel" childclass="vif" fuse="false">
        <!-- Looks along -z (the shaft axis) at the whole flywheel face, turning with it. -->
        <camera name="corotating" pos="0 0 0.65" fovy="45"/>

        <!-- Every fixed part: own body welded to the shaft, inertial at the shaft axis, so its
             inertia about the axis is exactly the paper's (no parallel-axis term added). -->
        <body name="outer_ring">
          <!-- Eq. 17: m_or = rho*pi*(R_oro^2 - R_ori^2)*b, J_oring = m_or/2*(R_oro^2 + R_ori^2). -->
          <inertial pos="0 0 0" mass="9.61798590896517"
                    diaginertia="0.190997170175533 0.190997170175533 0.365964363836125"/>
          <geom name="outer_ring" class="ring" mesh="outer_ring"/>
          <!-- Spring anchors on the ring's inner surface at 90 deg from the rod, R_i = R_ori. -->
          <site name="anchor_a" class="anchor" pos="0 0.19 0"/>
          <site name="anchor_b" class="anchor" pos="0 -0.19 0"/>
        </body>
        <body name="main_rod_1">
          <!-- Eq. 18: J_mr = m_mr/4*(d_mr^2/4 + l_mr^2/3), about the rod's own centre as printed:
               axial m d^2/8, transverse J_mr. d_mr = 0.03, l_mr = 0.165 m (Table 2). -->
          <inertial pos="0 0 0" mass="0.915558274026490"
                    diaginertia="0.000103000305827980 0.00212867298711159 0.00212867298711159"/>
          <geom name="main_rod_1" class="rod" size="0.015 0.0825" pos="0.105 0 0"/>
        </body>
        <body name="main_rod_2" quat="0 0 0 1">
          <inertial pos="0 0 0" mass="0.915558274026490"
                    diaginertia="0.000103000305827980 0.00212867298711159 0.00212867298711159"/>
          <geom name="main_rod_2" class="rod" size="0.015 0.0825" pos="0.105 0 0"/>
        </body>
        <!-- Eq. 19: J_sr = m_sr/4*(d_sr^2/4 + l_sr^2/3); d_sr = 0.005, l_sr = 0.165 m (Table 2).
             The paper does not place the support rods: drawn at 45, 135, 225, 315 deg. -->
        <body name="support_rod_1" quat="0.923879532511287 0 0 0.382683432365090">
          <inertial pos="0 0 0" mass="0.0254321742785136"
                    diaginertia="7.94755446203551e-08 5.77389831666880e-05 5.77389831666880e-05"/>
          <geom name="support_rod_1" class="rod" size="0.0025 0.0825" pos="0.105 0 0"/>
        </body>
        <body name="support_rod_2" quat="0.382683432365090 0 0 0.923879532511287">
          <inertial pos="0 0 0" mass="0.0254321742785136"
                    diaginertia="7.94755446203551e-08 5.77389831666880e-05 5.77389831666880e-05"/>
          <geom name="support_rod_2" class="rod" size="0.0025 0.0825" pos="0.105 0 0"/>
        </body>
        <body name="support_rod_3" quat="-0.382683432365090 0 0 0.923879532511287">
          <inertial pos="0 0 0" mass="0.0254321742785136"
                    diaginertia="7.94755446203551e-08 5.77389831666880e-05 5.77389831666880e-05"/>
          <geom name="support_rod_3" class="rod" size="0.0025 0.0825" pos="0.105 0 0"/>
        </body>
        <body name="support_rod_4" quat="-0.923879532511287 0 0 0.382683432365090">
          <inertial pos="0 0 0" mass="0.0254321742785136"
                    diaginertia="7.94755446203551e-08 5.77389831666880e-05 5.77389831666880e-05"/>
          <geom name="support_rod_4" class="rod" size="0.0025 0.0825" pos="0.105 0 0"/>
        </body>
        <body name="inner_ring">
          <!-- Eq. 20: m_ir = rho*pi*(r_iro^2 - r_iri^2)*b, J_iring = m_ir/2*(r_iro^2 + r_iri^2). -->
          <inertial pos="0 0 0" mass="0.431576290786898"
                    diaginertia="0.000427080704424534 0.000427080704424534 0.000134867590870906"/>
          <geom name="inner_ring" class="ring" mesh="inner_ring"/>
        </body>
        <!-- Eq. 15, J_fc: full steel discs of radius R_oro = 0.2 m whose thickness is solved so
             that J_vif(r_min, r_min) = 0.48 kg m^2 (Fig. 9f; the paper gives no cover size). -->
        <body name="face_cover_1">
          <inertial pos="0 0 0" mass="2.61129513680745"
                    diaginertia="0.0261144762197181 0.0261144762197181 0.0522259027361491"/>
          <geom name="face_cover_1" class="face_cover" size="0.2 0.00132356856335903"
                pos="0 0 0.0513235685633590"/>
        </body>
        <body name="face_cover_2">
          <inertial pos="0 0 0" mass="2.61129513680745"
                    diaginertia="0.0261144762197181 0.0261144762197181 0.0522259027361491"/>
          <geom name="face_cover_2" class="face_cover" size="0.2 0.00132356856335903"
                pos="0 0 -0.0513235685633590"/>
        </body>

        <!-- Sliders, Eq. 16: m_s = rho*pi/4*(d_so^2 - d_si^2)*l_s (rho = 7850 kg/m^3, not in the
             paper); own inertia m_s/12*(3/4*(d_so^2 + d_si^2) + l_s^2) about the two transverse
             axes (z is parallel to the shaft), m_s/8*(d_so^2 + d_si^2) about the rod (x). -->
        <body name="slider_1" childclass="slider" pos="0.035 0 0">
          <inertial pos="0 0 0" mass="1.33172112585671"
                    diaginertia="0.00149818626658883 0.000848972217733655 0.000848972217733655"/>
          <joint name="slider_1"/>
          <geom name="slider_1"/>
          <site name="slider_1"/>
        </body>
        <!-- Slider 2 on the other half of the rod: its frame is turned by pi about the shaft. -->
        <body name="slider_2" childclass="slider" pos="-0.035 0 0" quat="0 0 0 1">
          <inertial pos="0 0 0" mass="1.33172112585671"
                    diaginertia="0.00149818626658883 0.000848972217733655 0.000848972217733655"/>
          <joint name="slider_2"/>
          <geom name="slider_2"/>
          <site name="slider_2"/>
        </body>
      </body>
    </body>

    <!-- Fuel throttle-valve spindle (Eq. 11), beside the engine; it moves along world x,
         perpendicular to gravity. -->
    <body name="throttle_spindle" childclass="throttle" pos="0.34 -0.2 -0.3">
      <!-- m_tvs = 0.5 kg (Table 2); rotational inertia not in the paper (does not act). -->
      <inertial pos="0 0 0" mass="0.5" diaginertia="1e-4 1e-4 1e-4"/>
      <joint name="throttle"/>
      <geom name="throttle_spindle" type="cylinder" size="0.012 0.06" zaxis="1 0 0"/>
    </body>
  </worldbody>

  <tendon>
    <!-- Four springs, each from a slider centre to an anchor on the outer ring (Eqs. 9-10). -->
    <spatial name="spring_1a" class="spring">
      <site site="slider_1"/>
      <site site="anchor_a"/>
    </spatial>
    <spatial name="spring_1b" class="spring">
      <site site="slider_1"/>
      <site site="anchor_b"/>
    </spatial>
    <spatial name="spring_2a" class="spring">
      <site site="slider_2"/>
      <site site="anchor_a"/>
    </spatial>
    <spatial name="spring_2b" class="spring">
      <site site="slider_2"/>
      <site site="anchor_b"/>
    </spatial>
  </tendon>

  <actuator>
    <!-- ctrl = T_DE of Eq. 12 [N m], set by the governor every sample. -->
    <motor name="engine_torque" joint="shaft" gear="1"/>
    <!-- ctrl = T_load [N m] (Fig. 9a), opposing the rotation. -->
    <motor name="load_torque" joint="shaft" gear="-1"/>
    <!-- ctrl = PID output u; force k_G*R_a*u = 0.15*1*u N (Eq. 11, Table 2). -->
    <motor name="throttle_actuator" joint="throttle" gear="0.15"/>
  </actuator>

  <keyframe>
    <!-- Rated state: 150 rad/s (Table 2), sliders at r_eq(150 rad/s) = r_max, throttle at
         x0 = 5 mm; ctrl holds T_DE = d = 15.042 N m and u = K_stvs*x0/(k_G*R_a). -->
    <key name="rated" qpos="0 0.175 0.175 0.005" qvel="150 0 0 0"
         ctrl="15.042 0 11.4666666666667"/>
  </keyframe>
</mujoco>
