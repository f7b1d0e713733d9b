# A generic truck loader crane of the 10-12 t·m class with one hydraulic extension.
#
# Geometry and joint limits come from truck-loader.urdf (a ROS-style URDF whose boom zero is the
# horizontal boom; boomtool converts it to its own convention: θ1 from the vertical, θ2 relative
# to the main boom, position = URDF value + zero offset). This file adds what URDF cannot hold:
# direction-dependent speeds, braking zones, lift data, control settings, a first-guess d3
# schedule and a work cycle.
# Fields given under joints override or extend the URDF's; limits stay the URDF's but the jib's
# upper one (see joints.jib).
#
# All figures are typical of public data sheets for cranes of this class, not one maker's model.
# Frame: z = 0 at the slewing bearing (about 1.5 m above the ground on a typical truck chassis);
# slew 0 deg points rearward over the truck bed, -90 deg to the truck's right-hand side.
#
# Units are in the keys: _m, _mm, _deg, _rad_per_s, _m_per_s, _bar, _kg, _n. SI inside boomtool.
boomtool_spec: 1
metadata:
  name: truck-loader
  manufacturer: generic
  variant: 12 t·m class, one hydraulic extension
  notes: Geometry and limits in truck-loader.urdf; speeds, lift data and cycle here.
geometry:
  urdf: truck-loader.urdf   # d0 = 1.9 m, d1 = 3.9 m, d2 = 3.0 m (column, main boom, jib)
joints:
  slew:                     # θ0, ±200 deg at 30 deg/s from the URDF
    braking_zone_deg: 10
    accel_rad_per_s2: 0.35
    decel_rad_per_s2: 0.5
  boom:                     # θ1 from the vertical, 10..100 deg (URDF: -80..+10 deg from horizontal)
    # positive = boom down (cylinder retracting, rod side: faster); negative = boom up
    speed_pos_rad_per_s: 0.36
    speed_neg_rad_per_s: 0.28
    braking_zone_deg: 4
    # ramps (a crane ECU ramps every function): full speed in about 0.4 s, a stop from full in
    # about 0.3 s (valve-controller ramp times are 0.2-1.0 s; docs/scenarios.md)
    accel_rad_per_s2: 0.9
    decel_rad_per_s2: 1.2
  jib:                      # θ2 relative to the main boom, 3..150 deg (URDF: 3..175 deg)
    # The URDF's 175 deg needs a linkage: this two-pin jib cylinder passes dead centre at
    # 157.8 deg (its lever arm changes sign), which `boomtool validate` rejects, so the range
    # stops at 150 deg (lever still 0.04 m there).
    upper_deg: 150
    # positive = jib folding in (cylinder retracting: faster); negative = jib out
    speed_pos_rad_per_s: 0.40
    speed_neg_rad_per_s: 0.32
    braking_zone_deg: 5
    accel_rad_per_s2: 1.0
    decel_rad_per_s2: 1.3
  extension:                # d3, 0..1.6 m at 0.35 m/s from the URDF (both directions)
    braking_zone_m: 0.08
    accel_m_per_s2: 0.9
    decel_m_per_s2: 1.2
control:
  tracking_gain_per_s: 20   # k in ḋ3 = f ṙ + g ż + k (d3_schedule − d3)
schedule:
  # Fitted by `boomtool fit booms/truck-loader.yaml` (boomtool 0.1.0, circles, 200x200 map)
  # when the jib went to 175 deg: capacity ratio mean 0.948, p5 0.527 over the workspace; with
  # the 150 deg limit 0.987, p5 0.973 (`boomtool report`, 120x120 map). Both inner circles pass behind the
  # slewing axis, so the two zones meet continuously wherever the tip can be (r >= 0).
  type: circles
  z_c_m: 2.1395
  upper: {r_centre_m: -0.4336, rho_min_m: 6.7437, rho_max_m: 8.6396}
  lower: {r_centre_m: 2.9297, rho_min_m: 3.3804, rho_max_m: 5.2763}
lift:
  # Sized to the 12 t·m class: lift.capacity gives about 11-13 t·m from 4 m to 8 m reach.
  actuators:
    boom:
      cylinder:             # near-vertical, under the main boom, base low on the column;
                            # pushes to lift, lever 0.11-0.27 m over the boom's range
        base_m: [-1.40, 0.05]     # column frame (u up, v outward), from the boom joint
        rod_end_m: [0.26, 0.08]   # boom frame (u along the boom, v the side it swings to,
                                  # i.e. below the boom when it is horizontal)
        bore_mm: 160
        rod_mm: 90
        relief_pressure_bar: 300
    jib:
      cylinder:             # on top of the main boom (-v), as in paper-forwarder.yaml
        base_m: [-2.50, -0.40]    # boom frame, from the jib joint
        rod_end_m: [-0.28, -0.17] # jib frame, from the jib joint: a lever behind the knuckle,
                                  # on the jib's top side (pulls to hold a load)
        bore_mm: 125
        rod_mm: 70
        relief_pressure_bar: 300
  extension_force_n: 35000  # holding force of the extension cylinder
  links:
    boom: {mass_kg: 380, com_m: 1.9}       # com along the link from its joint
    jib: {mass_kg: 260, com_m: 1.5}
    extension: {mass_kg: 110, com_m: 2.2}  # from the jib joint with d3 = 0
  tool_mass_kg: 150         # pallet fork with its rotator and link
hydraulics:
  # One fixed pump feeds every function (typical for a truck loader of this class). Boom and jib
  # displacements follow from their cylinders in the lift data; the extension is a 63/40 mm
  # cylinder (piston 3.12 L/m out, annulus 1.86 L/m in), the slew a rack-and-pinion motor.
  pump_flow_l_per_min: 60
  displacement:
    slew: {pos_l_per_rad: 0.45, neg_l_per_rad: 0.45}
    extension: {pos_l_per_m: 3.12, neg_l_per_m: 1.86}
cycles:
  # Pick a pallet from the ground beside the truck (right-hand side, r = 5 m, ground 1.5 m below
  # the slewing bearing), lift it over the side boards, slew over the bed and set it down on the
  # bed near the column (bed about 0.3 m below the bearing, the fork's tip just above it).
  - name: truck-load
    speed_m_per_s: 0.5
    waypoints_m: [[5.0, -1.5], [5.0, 1.2], [3.2, 1.2], [3.2, -0.2]]
    slew_deg: [-90, -90, -30, 0]
requirements:
  # What the data sheet promises (typical of the 10-12 t·m class), judged by check's
  # rated_load, pressure_margin, stability, structure and stroke gates.
  dynamic_factor: 1.15        # boomtool's default (EN 12999 derives it from the hoisting class)
  height_band_m: [0.5, 2.5]   # every chart point holds at tip heights 0.5-2.5 m
  load_chart:                 # payload without the 150 kg fork
    - {reach_m: 3.0, payload_kg: 2400}
    - {reach_m: 4.0, payload_kg: 2050}
    - {reach_m: 5.0, payload_kg: 1800}
    - {reach_m: 6.0, payload_kg: 1600}
    - {reach_m: 7.0, payload_kg: 1450}
    - {reach_m: 7.5, payload_kg: 1300}
    - {reach_m: 8.0, payload_kg: 1100}
  stability:
    # the truck's frame: x forward, y to the left, the crane behind the cab
    vehicle_mass_kg: 11000    # chassis, subframe, crane base and column
    vehicle_com_m: [-1.4, 0.0]
    slew_axis_m: [0.0, 0.0]
    slew_zero_deg: 180        # slew 0 points rearward over the bed
    # front wheels, outriggers (extended, 4.4 m spread), rear wheels
    supports_m: [[1.6, 1.0], [1.6, -1.0], [-0.3, -2.2], [-3.9, -1.0], [-3.9, 1.0], [-0.3, 2.2]]
    margin: 1.25              # boomtool's default
  structure:
    boom: {section_modulus_cm3: 450, yield_strength_mpa: 700}
    jib: {section_modulus_cm3: 260, yield_strength_mpa: 700}
    safety_factor: 1.5        # boomtool's default
