# The forwarder crane of Löfgren, "Kinematic Control of Redundant Knuckle Booms" (a Cranab 850).
#
# Joint limits, speed limits, the one-circle schedule and the A-B-C cycle are the paper's.
# RECONSTRUCTED, not from the paper: the link lengths d0, d1, d2 (the paper does not give them;
# these reproduce its table of segment times, see shared/notes/paper-errata.md), the d3 tracking
# gain and its limit (the paper leaves the return to the schedule open), d3max = 1.4 m
# (printed "14 m"), and the
# whole lift section (typical figures for a 8-9 t·m forwarder crane, for the fit).
#
# Units are in the keys: _m, _deg, _rad_per_s, _bar, _mm, _kg, _n. SI inside boomtool.
boomtool_spec: 1
metadata:
  name: paper-forwarder
  manufacturer: Cranab (as studied by Löfgren)
  variant: "850, reconstructed"
  notes: d0, d1, d2, tracking gain and lift data reconstructed; see the header comment.
geometry:
  column_height_m: 1.6    # d0: main boom joint above the slewing base (reconstructed)
  boom_length_m: 3.7      # d1 (reconstructed)
  jib_length_m: 3.24      # d2: jib up to the extension's zero (reconstructed)
joints:
  slew:
    lower_deg: -190
    upper_deg: 190
    speed_deg_per_s: 40
  boom:                   # θ1 from the vertical
    lower_deg: 8
    upper_deg: 123
    speed_rad_per_s: 0.88
  jib:                    # θ2 relative to the main boom
    lower_deg: 2
    upper_deg: 178
    speed_rad_per_s: 1.23
  extension:              # d3
    lower_m: 0.0
    upper_m: 1.4
    speed_m_per_s: 0.42
control:
  tracking_gain_per_s: 20   # k in ḋ3 = f ṙ + g ż + k (d3_schedule − d3) (reconstructed)
  tracking_share_fraction: 5   # |k (d3_schedule − d3)| <= 5 × tip speed (reconstructed)
schedule:                   # the paper's simulation: one circle, r1 = r2 = r_c
  type: circles
  z_c_m: 0.65
  upper: {r_centre_m: 3.5, rho_min_m: 3.5, rho_max_m: 4.9}
  lower: {r_centre_m: 3.5, rho_min_m: 3.5, rho_max_m: 4.9}
lift:
  actuators:
    boom:
      # The paper's 115 deg boom range is more than one direct cylinder can give: these pins
      # need a 4.67:1 pin-to-pin travel, so check's stroke gate fails on purpose (a real crane
      # drives such a range through a linkage, a torque_curve; the paper's figures use this).
      cylinder:             # under the main boom, base low on the column
        base_m: [-0.95, 0.30]     # column frame (u up, v outward), from the boom joint
        rod_end_m: [0.95, 0.28]   # boom frame (u along the boom, v its underside), from the joint
        bore_mm: 110
        rod_mm: 63
        relief_pressure_bar: 240
    jib:
      # The jib's 176° range needs a linkage, which two pins cannot describe: a torque curve
      # from a notional 100/56 mm cylinder at 240 bar (188 kN push, 129 kN pull) through a
      # linkage lever of 0.22-0.40 m. Pushing (folding the jib out, the negative direction)
      # holds the load.
      torque_curve:
        position_deg: [0, 45, 90, 135, 180]
        torque_neg_nm: [47000, 67700, 75200, 63900, 41400]
        torque_pos_nm: [32300, 46400, 51600, 43900, 28400]
  extension_force_n: 16000
  links:
    boom: {mass_kg: 420, com_m: 1.85}
    jib: {mass_kg: 260, com_m: 1.60}
    extension: {mass_kg: 95, com_m: 2.7}
  tool_mass_kg: 180         # rotator and grapple
cycles:
  - name: paper-abc
    speed_m_per_s: 1.0
    waypoints_m: [[1.5, 1.0], [5.5, 1.0], [5.5, -3.0], [1.5, 1.0]]
requirements:
  # What a forwarder crane of this class promises (typical figures, not the paper's), judged by
  # check's rated_load, pressure_margin, stability, structure and stroke gates.
  dynamic_factor: 1.15        # boomtool's default (ISO 11850 / EN 12999 set their own)
  height_band_m: [0.0, 2.0]   # loading the bunk: every chart point holds at tip heights 0-2 m
  load_chart:                 # payload without the 180 kg grapple and rotator
    - {reach_m: 3.0, payload_kg: 1100}
    - {reach_m: 4.0, payload_kg: 1150}
    - {reach_m: 5.0, payload_kg: 1250}
    - {reach_m: 6.0, payload_kg: 1250}
    - {reach_m: 7.0, payload_kg: 1150}
    - {reach_m: 8.0, payload_kg: 800}
  stability:
    # the forwarder's frame: x forward, y to the left; the crane sits behind the cab
    vehicle_mass_kg: 13000    # machine with the crane's base and column, empty bunk
    vehicle_com_m: [-0.8, 0.0]
    slew_zero_deg: 180        # slew 0 points rearward over the bunk
    # the two bogies' wheel contacts (2.5 m track)
    supports_m: [[1.9, 1.25], [0.5, 1.25], [-2.8, 1.25], [-4.2, 1.25],
                 [-4.2, -1.25], [-2.8, -1.25], [0.5, -1.25], [1.9, -1.25]]
    margin: 1.25              # boomtool's default
  structure:
    boom: {section_modulus_cm3: 500, yield_strength_mpa: 700}
    jib: {section_modulus_cm3: 300, yield_strength_mpa: 700}
    safety_factor: 1.5        # boomtool's default
