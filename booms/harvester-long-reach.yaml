# A long-reach harvester crane: 10.8 m class, with a 2.8 m telescopic extension on the jib.
#
# ILLUSTRATIVE DESIGN, NOT A MANUFACTURER'S DATA. The figures are in the range of published
# brochure figures for 10-11 m harvester cranes of the large wheeled harvesters (gross reach,
# slewing angle and speed, head weight); every length, angle, speed, mass and actuator figure
# below was chosen by us to be plausible and consistent, not copied from one machine. Do not use
# it to rate a real crane.
#
# Coordinates: z = 0 at the slewing bearing, which sits about 2.0 m above the ground on this
# machine; r is the horizontal radius from the slewing axis. The tip (TCP) is the rotator link at
# the extension's end; the harvester head hangs about 1.1-1.2 m below it, so a felling cut just
# above the stump puts the tip at z ≈ -0.9 m.
#
# Conventions (see docs/spec-format.md): θ1 (boom) from the vertical, growing as the boom goes
# down; θ2 (jib) relative to the main boom, 0 = in line, growing as the jib folds in; d3 along the
# jib. speed_pos is the speed in the joint's positive direction (θ1, θ2, d3 growing).
#
# Direction-dependent speeds: with the same oil flow a cylinder RETRACTS faster than it extends,
# by the area ratio A_bore / A_annulus (1.45 for 170/95, 1.46 for 160/90, 1.70 for 70/45). Here
# the faster direction of each joint is the one in which its cylinder retracts: boom down (the
# boom cylinder pushes under the boom to raise it), jib folding in (the jib cylinder pushes
# through its linkage to open the jib), extension in. The ratios chosen (1.2-1.3) are smaller
# than the area ratios: the valve's port flows are trimmed for the lowering and folding
# directions, as is usual.
#
# Units are in the keys: _m, _mm, _deg, _rad_per_s, _m_per_s, _bar, _knm, _n, _kg. SI inside.
boomtool_spec: 1
metadata:
  name: harvester-long-reach
  manufacturer: generic (illustrative)
  variant: "10.8 m reach, 2.8 m extension"
  notes: >-
    Illustrative long-reach harvester crane in the 10-11 m class, designed from the range of
    public brochure figures; not a manufacturer's data. Boom on a direct cylinder, jib on a
    linkage given as a torque curve.
geometry:
  column_height_m: 1.9    # d0: main boom joint above the slewing bearing
  boom_length_m: 4.6      # d1: main boom joint to jib joint
  jib_length_m: 3.45      # d2: jib joint to the tip with the extension fully in (d3 = 0)
  # Gross reach 4.6 + 3.45 + 2.8 = 10.85 m with boom and jib in line; 10.84 m within the limits.
joints:
  slew:                   # θ0: rack-and-pinion slewing, same speed both ways
    lower_deg: -125
    upper_deg: 125
    speed_deg_per_s: 35
    braking_zone_deg: 6
    # ramps (a crane ECU ramps every function): full speed in about 0.4 s, a stop from full in
    # about 0.3 s (valve-controller ramp times are 0.2-1.0 s; docs/scenarios.md)
    accel_rad_per_s2: 1.2
    decel_rad_per_s2: 1.5
  boom:                   # θ1 from the vertical: 10 deg = nearly upright, 120 deg = 30 deg below horizontal
    lower_deg: 10
    upper_deg: 120
    speed_pos_rad_per_s: 0.55   # θ1 growing: boom going down, boom cylinder retracting
    speed_neg_rad_per_s: 0.45   # θ1 shrinking: boom going up, boom cylinder extending
    braking_zone_deg: 4
    accel_rad_per_s2: 1.4
    decel_rad_per_s2: 1.8
  jib:                    # θ2 relative to the main boom: 5 deg = almost straight, 175 deg = folded in
    lower_deg: 5
    upper_deg: 175
    speed_pos_rad_per_s: 0.90   # θ2 growing: jib folding in, jib cylinder retracting
    speed_neg_rad_per_s: 0.75   # θ2 shrinking: jib opening out, jib cylinder extending
    braking_zone_deg: 5
    accel_rad_per_s2: 2.2
    decel_rad_per_s2: 3.0
  extension:              # d3: telescope inside the jib
    lower_m: 0.0
    upper_m: 2.8
    speed_pos_m_per_s: 0.55     # d3 growing: telescope cylinder extending
    speed_neg_m_per_s: 0.70     # d3 shrinking: telescope cylinder retracting
    braking_zone_mm: 50
    accel_m_per_s2: 1.7
    decel_m_per_s2: 2.3
control:
  tracking_gain_per_s: 20   # k in ḋ3 = f ṙ + g ż + k (d3_schedule − d3), as for the paper boom
schedule:
  # Two zones (paper Fig. 6) with different centres: above z_c the band is centred close to the
  # column, so the telescope comes out early when reaching over obstacles; below z_c the centre
  # lies further out, keeping the telescope in while the head works near the ground close to the
  # machine. Rules: equal band widths (2.5 m both) and the same start C on z = z_c:
  # r_centre + rho_min = 6.0 m in both zones (so the end D is at 8.5 m in both).
  type: circles
  z_c_m: 0.5
  upper: {r_centre_m: 2.0, rho_min_m: 4.0, rho_max_m: 6.5}
  lower: {r_centre_m: 3.5, rho_min_m: 2.5, rho_max_m: 5.0}
  d3_low_m: 0.0             # fully in inside rho_min
  d3_high_m: 2.6            # 0.2 m short of the end stop, leaving the controller room to track
lift:
  # Static capacity from these figures (boomtool.lift): about 1270 kg beyond the head at full
  # reach (θ1 = 90, θ2 = 5 deg, d3 = 2.8 m), limited by the boom cylinder; about 2000 kg at 8 m.
  actuators:
    boom:
      cylinder:             # direct cylinder under the main boom, base on the column front
        base_m: [-0.50, 0.20]     # column frame (u up, v outward), from the boom joint
        rod_end_m: [1.80, 0.40]   # boom frame: 1.8 m along the boom, 0.4 m to its lower side (v > 0)
        # Pin-to-pin length 2.26 m at θ1 = 10 deg, 1.38 m at 120 deg (stroke 0.88 m); lever arm
        # 0.31-0.53 m, so 180-310 kN·m at relief.
        bore_mm: 170
        rod_mm: 95
        relief_pressure_bar: 260
    jib:
      # A 170 deg jib range needs a linkage at the knuckle, which a two-pin cylinder cannot
      # describe, so the jib is given as the torque at the knuckle: a 160/90 mm cylinder at
      # 260 bar (push 523 kN, pull 357 kN) times the linkage's effective lever arm, taken as
      # 0.36 m with the jib straight, 0.42 m at 30-60 deg (the long-reach working range) and
      # falling to 0.24 m folded in, where the head is close and the load moment small.
      torque_curve:
        position_deg: [5, 30, 60, 90, 120, 150, 175]
        torque_pos_knm: [129, 150, 150, 143, 121, 100, 86]    # folding in: cylinder pulls (annulus)
        torque_neg_knm: [188, 220, 220, 209, 178, 146, 125]   # opening out, holding the load: cylinder pushes
  extension_force_n: 58000  # telescope cylinder 70/45 mm, annulus side at 260 bar (holds the load pulling it out)
  links:                    # masses [kg]; com along the link from its own joint [m]
    boom: {mass_kg: 650, com_m: 2.2}
    jib: {mass_kg: 420, com_m: 1.6}
    extension: {mass_kg: 170, com_m: 2.4}   # from the jib joint with d3 = 0; moves out with d3
  tool_mass_kg: 1050        # harvester head about 950 kg plus rotator and link
hydraulics:
  # Load-sensing pump, illustrative. The jib is driven through a linkage (torque curve above),
  # so its displacement is given: a 160/90 mm cylinder (20.1 L/m piston, 13.7 L/m annulus)
  # through a ~0.33 m lever. Extension: a 70/45 mm cylinder; slew: two rack cylinders.
  pump_flow_l_per_min: 220
  displacement:
    slew: {pos_l_per_rad: 1.1, neg_l_per_rad: 1.1}
    jib: {pos_l_per_rad: 4.5, neg_l_per_rad: 6.6}
    extension: {pos_l_per_m: 3.85, neg_l_per_m: 2.26}
cycles:
  # The tip from its rest next to the cab, close to the ground, up over the undergrowth, down to
  # a stump at 8 m (near) or 9 m (far), lifting the felled tree clear, bringing it in to the
  # processing position at the side and back to rest. Slew angles per waypoint, within ±125 deg.
  - name: fell-near
    speed_m_per_s: 1.2
    waypoints_m: [[3.0, -1.2], [5.5, 0.3], [8.0, -0.9], [8.0, -0.2], [4.0, -0.4], [3.0, -1.2]]
    slew_deg: [0, 20, 35, 35, -25, 0]
  - name: fell-far
    speed_m_per_s: 1.0
    waypoints_m: [[3.0, -1.2], [6.0, 0.8], [9.0, -0.9], [9.0, -0.1], [3.5, -0.4], [3.0, -1.2]]
    slew_deg: [0, 10, 15, 15, 60, 0]
requirements:
  # What a 10.8 m harvester crane of this class promises (illustrative, like the rest of this
  # file), judged by check's rated_load, pressure_margin, stability, structure and stroke gates.
  dynamic_factor: 1.15        # boomtool's default (ISO 11850 / EN 12999 set their own)
  height_band_m: [-1.0, 1.0]  # felling and processing heights of the tip
  load_chart:                 # payload (a stem) without the 1050 kg head
    - {reach_m: 3.0, payload_kg: 3600}
    - {reach_m: 4.0, payload_kg: 3400}
    - {reach_m: 5.0, payload_kg: 3000}
    - {reach_m: 6.0, payload_kg: 2500}
    - {reach_m: 7.0, payload_kg: 2000}
    - {reach_m: 8.0, payload_kg: 1400}
    - {reach_m: 9.0, payload_kg: 1050}
    - {reach_m: 10.0, payload_kg: 800}
  stability:
    # the harvester's frame: x forward, y to the left; the crane sits behind the cab
    vehicle_mass_kg: 22000    # six-wheel harvester with the crane's base and column
    vehicle_com_m: [-0.6, 0.0]
    slew_zero_deg: 0          # slew 0 points forward, ±125 deg to either side
    supports_m: [[2.2, 1.5], [0.8, 1.5], [-3.0, 1.45], [-3.0, -1.45], [0.8, -1.5], [2.2, -1.5]]
    margin: 1.25              # boomtool's default
  structure:
    boom: {section_modulus_cm3: 1400, yield_strength_mpa: 700}
    safety_factor: 1.5        # boomtool's default
