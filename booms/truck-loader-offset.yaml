# The truck loader of truck-loader.yaml with the offsets of a real crane (issue 14).
#
# Same links, limits, speeds, lift data, hydraulics and cycle as truck-loader.yaml, but the boom
# is not the paper's idealised one: the main-boom pivot sits 0.3 m out from the slewing axis, the
# jib joint 0.1 m above the main boom's line, the extension runs 0.15 m beside (above) the jib's
# line, the fork's tip is 0.2 m beyond the extension's end, and the arm swings in a plane 0.25 m
# beside the slewing axis (on the side the tip moves to as the slew angle grows).
# Offsets are along each link's normal n = (−cos φ, sin φ), which points up when the link points
# horizontally outward (docs/spec-format.md, docs/control.md). Typical values, not one maker's.
# The geometry is written out here (URDF import of offsets is issue 14's URDF part): d0, d1, d2
# and the joint limits are those of truck-loader.urdf in boomtool's convention.
# The schedule was re-fitted for this geometry with `boomtool fit` (see schedule).
#
# Units are in the keys: _m, _mm, _deg, _rad_per_s, _m_per_s, _bar, _kg, _n. SI inside boomtool.
boomtool_spec: 1
metadata:
  name: truck-loader-offset
  manufacturer: generic
  variant: 12 t·m class, one hydraulic extension, real offsets
  notes: truck-loader with pivot, jib joint, extension, tool and lateral offsets.
geometry:
  column_height_m: 1.9
  boom_length_m: 3.9
  jib_length_m: 3.0
  pivot_offset_m: 0.3        # main-boom pivot out from the slewing axis
  lateral_offset_m: 0.25     # arm's plane beside the slewing axis
  jib_joint_offset_m: 0.1    # jib joint above the main boom's line
  extension_offset_m: 0.15   # extension axis above the jib's line
  tool_along_m: 0.2          # fork tip beyond the extension's end
joints:
  slew:                     # θ0, ±200 deg at 30 deg/s (as truck-loader.urdf)
    lower_deg: -200
    upper_deg: 200
    speed_deg_per_s: 30
    braking_zone_deg: 10
    accel_rad_per_s2: 0.35
    decel_rad_per_s2: 0.5
  boom:                     # θ1 from the vertical, 10..100 deg
    lower_deg: 10
    upper_deg: 100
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
    lower_deg: 3
    upper_deg: 150
    # positive = jib folding in (cylinder retracting: faster); negative = jib out
    speed_pos_rad_per_s: 0.40
    speed_neg_rad_per_s: 0.32
    braking_zone_deg: 5
    accel_rad_per_s2: 1.0
    decel_rad_per_s2: 1.3
  extension:                # d3, 0..1.6 m at 0.35 m/s (both directions)
    lower_m: 0.0
    upper_m: 1.6
    speed_m_per_s: 0.35
    braking_zone_m: 0.08
    accel_m_per_s2: 0.9
    decel_m_per_s2: 1.2
control:
  tracking_gain_per_s: 20   # k in ḋ3 = f ṙ + g ż + k (d3_schedule − d3)
schedule:
  # Re-fitted for the offsets by `boomtool fit booms/truck-loader-offset.yaml` (circles, 200x200
  # map, design speed 0.5 m/s): capacity ratio mean 0.969, p5 0.861 over the workspace.
  type: circles
  z_c_m: 2.1938
  upper: {r_centre_m: -2.5709, rho_min_m: 8.1448, rho_max_m: 11.5734}
  lower: {r_centre_m: 2.6351, rho_min_m: 2.9388, rho_max_m: 6.3674}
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
  # The truck loader's data sheet (truck-loader.yaml), re-rated for this geometry: judged by
  # check's rated_load, pressure_margin, stability, structure and stroke gates.
  dynamic_factor: 1.15        # boomtool's default (EN 12999 derives it from the hoisting class)
  height_band_m: [0.0, 2.0]   # every chart point holds at tip heights 0-2 m
  load_chart:                 # payload without the 150 kg fork
    - {reach_m: 3.0, payload_kg: 2650}
    - {reach_m: 4.0, payload_kg: 2300}
    - {reach_m: 5.0, payload_kg: 1950}
    - {reach_m: 6.0, payload_kg: 1700}
    - {reach_m: 7.0, payload_kg: 1500}
    - {reach_m: 7.5, payload_kg: 1400}
    - {reach_m: 8.0, payload_kg: 1250}
  stability:
    # the truck's frame: x forward, y to the left, the crane behind the cab
    vehicle_mass_kg: 11000    # chassis, subframe, crane base and column
    vehicle_com_m: [-1.4, 0.0]
    slew_zero_deg: 180        # slew 0 points rearward over the bed
    # front wheels, outriggers (extended, 4.4 m spread), rear wheels
    supports_m: [[1.6, 1.0], [1.6, -1.0], [-0.3, -2.2], [-3.9, -1.0], [-3.9, 1.0], [-0.3, 2.2]]
    margin: 1.25              # boomtool's default
  structure:
    boom: {section_modulus_cm3: 450, yield_strength_mpa: 700}
    jib: {section_modulus_cm3: 260, yield_strength_mpa: 700}
    safety_factor: 1.5        # boomtool's default
