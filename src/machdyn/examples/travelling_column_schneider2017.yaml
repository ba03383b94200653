# The 5-axis travelling-column clay-milling machine of Schneider, Haumer, Koeckeis (2017),
# "Modelling and Simulation of the passive Structure of a 5-Axis-Milling Machine with rigid
# and flexible bodies", 12th Int. Modelica Conference, doi:10.3384/ecp17132389 (paper 001),
# built the way the paper builds it: rigid adapter plate, compound slide and milling head,
# carriage-rail pairs as springs of catalogue stiffness, the Z-tower as a reduced FE body
# (modal body) with the slide running along interface nodes of its rails, the Y-cantilever
# as a flexible beam with the paper's trapezoidal section and a cast-iron + polymer-concrete
# (Hydropol) rule-of-mixtures material (eqs 1-3). docs/travelling-column-example.md lists
# every value, its source, and what the paper leaves open; examples/travelling_column_study.py
# computes the figures the docs quote.
#
# Frame (machine frame, m): X the column's travel along the bed, Y the cantilever's travel
# (towards the workpiece, +Y), Z up. The tower's base is at z = 0; its front face (the face
# with the two Z rails, towards +X) is the plane x = 0.065 m. Paper 001 gives its right rail
# nodes at x = 65 mm, y = 118.83 mm, z = 58.89 ... 2859 mm (Fig. 9): that is read here as the
# rail on the front face nearer the milling head (+Y); the left rail is its mirror image at
# y = -118.83 mm (not in the paper).
#
# Values the paper leaves open (chosen here, each discussed in the docs):
# - tower: welded steel box (S355: 210 GPa, nu 0.3, 7850 kg/m^3), 0.45 m (X) x 0.40 m (Y)
#   x 2.9 m, walls 20 mm, diaphragms every 0.5 m; clamped rigidly on the adapter plate.
#   Meshed by gmsh (10-node tetrahedra of 80 mm), plain Craig-Bampton with 20
#   fixed-interface modes as the paper reduces it (`corrections: none`; machdyn's default
#   inertia corrections would add 186 DOF and bring its frequencies closer to the
#   unreduced solid's, docs/modal-bodies.md), cached. Interface nodes on both rails and on the Z motor's magnet track (y = 0)
#   at the paper's six heights plus four more that close its gaps of 0.56 and 0.96 m
#   (spacing <= 0.40 m, the Z carriage spacing); 31 interfaces, 206 DOF (paper: 221 DOF).
# - adapter plate: rigid steel plate 0.8 x 0.7 x 0.08 m (352 kg) on four roller carriages
#   (size 35: 1.5e9 N/m normal, 1.2e9 N/m lateral), rails 0.6 m apart, carriages 0.6 m apart.
# - compound slide: rigid steel plate 0.5 (Y) x 0.6 (Z) x 0.06 m (X) with eight carriages and
#   two motor primaries, 170 kg. Z and Y guides: four-row ball carriages of size 25,
#   4.5e8 N/m normal, 4.0e8 N/m lateral (catalogue rigidity, medium preload); no moment
#   stiffness of a single carriage (the paper's carriage is three translational springs).
#   Z carriages 0.4 m apart along each rail; Y carriages on the slide 0.5 m apart in Y, the
#   cantilever's two rails 0.12 m apart on its back (wide) face.
# - Y-cantilever: one Euler-Bernoulli beam of 20 elements, 2.0 m long (the paper gives no
#   length), section the paper's trapezoid with its wide side a = 0.183 m as the back face
#   towards the slide (where the rails sit) and its height h = 0.125 m along X;
#   cast wall 10 mm all round, so the cast share of the section is Vf = 0.27436 (the rest
#   Hydropol filling: 30 GPa, nu 0.2, 2300 kg/m^3, a cement-bound mineral filling); grey
#   cast iron 110 GPa, nu 0.26, 7200 kg/m^3. Y travel 0 ... 1.0 m (overhang from the front Y
#   carriage 0.5 ... 1.5 m).
# - milling head (not given: "defined by design data"): C housing 40 kg, B fork 25 kg,
#   spindle 20 kg, rigid; C axis along the cantilever's centroid line at its end, B axis
#   (along X at C = 0) 0.2 m further on, tool tip (TCP) 0.35 m from the B axis along +Y.
#   C bearing 3e9 N/m axial, 1.5e9 N/m radial, 1e7 N m/rad tilt (an axial-radial bearing of
#   about 200 mm bore); B bearings (a fork, two bearings 0.25 m apart) 1.5e9 N/m axial,
#   2e9 N/m radial, 3e7 N m/rad tilt.
# - drives: servo stiffness k = m (2 pi 50 Hz)^2 of each axis' moved mass (inertia), i.e. the
#   moved part alone on its drive would ring at 50 Hz, a usual position-loop bandwidth of
#   direct drives: X 1.6e8 N/m (1.6 t), Z 3.9e7 N/m (393 kg), Y 2.2e7 N/m (223 kg) linear
#   motors; B and C torque motors (ratio 1) 4.9e4 and 4.4e4 N m/rad (0.498 and
#   0.445 kg m^2 about their axes).
machdyn: 1
name: 5-axis travelling-column milling machine (Schneider et al. 2017)
gravity: [0, 0, -9.81]

materials:
  steel: {E: 210.0e9, nu: 0.3, density: 7850}
  cast_iron: {E: 110.0e9, nu: 0.26, density: 7200}
  hydropol: {E: 30.0e9, nu: 0.2, density: 2300}
  cantilever_composite:              # paper 001 eqs 1-3, Vf = A_cast / A_section
    mixture:
      - {material: cast_iron, fraction: 0.27436}
      - {material: hydropol, fraction: 0.72564}

sections:
  cantilever_section:                # paper 001 Fig. 7 (a = 0.183, c = 0.12, h = 0.125 m)
    type: polygon
    vertices: [[0.0, 0.0], [0.183, 0.0], [0.1515, -0.125], [0.0315, -0.125]]

bodies:
  ground: {type: ground}             # the machine bed
  adapter:
    type: rigid
    mass: 352
    com: [-0.16, 0.0, -0.04]
    inertia: [14.56, 18.96, 33.14]
  tower:
    type: modal
    mesh: {generate: column, width: 0.45, depth: 0.40, height: 2.9, wall: 0.02,
           element_size: 0.08, order: 2, origin: [-0.16, 0.0, 0.0],
           ribs: [0.5, 1.0, 1.5, 2.0, 2.5]}
    material: steel
    modes: 20
    corrections: none
    interfaces:
      base: {at: [-0.16, 0.0, 0.0], radius: 1.0, on: base, kind: rigid}
      r1: {at: [0.065, 0.11883, 0.05889], radius: 0.05, on: x1}   # paper node 91474
      r2: {at: [0.065, 0.11883, 0.381], radius: 0.05, on: x1}     # paper node 89818
      r3: {at: [0.065, 0.11883, 0.661], radius: 0.05, on: x1}
      r4: {at: [0.065, 0.11883, 0.941], radius: 0.05, on: x1}     # paper node 87098
      r5: {at: [0.065, 0.11883, 1.221], radius: 0.05, on: x1}
      r6: {at: [0.065, 0.11883, 1.501], radius: 0.05, on: x1}     # paper node 84378
      r7: {at: [0.065, 0.11883, 1.900], radius: 0.05, on: x1}     # paper node 82440
      r8: {at: [0.065, 0.11883, 2.21867], radius: 0.05, on: x1}
      r9: {at: [0.065, 0.11883, 2.53933], radius: 0.05, on: x1}
      r10: {at: [0.065, 0.11883, 2.859], radius: 0.05, on: x1}    # paper node 77710
      l1: {at: [0.065, -0.11883, 0.05889], radius: 0.05, on: x1}
      l2: {at: [0.065, -0.11883, 0.381], radius: 0.05, on: x1}
      l3: {at: [0.065, -0.11883, 0.661], radius: 0.05, on: x1}
      l4: {at: [0.065, -0.11883, 0.941], radius: 0.05, on: x1}
      l5: {at: [0.065, -0.11883, 1.221], radius: 0.05, on: x1}
      l6: {at: [0.065, -0.11883, 1.501], radius: 0.05, on: x1}
      l7: {at: [0.065, -0.11883, 1.900], radius: 0.05, on: x1}
      l8: {at: [0.065, -0.11883, 2.21867], radius: 0.05, on: x1}
      l9: {at: [0.065, -0.11883, 2.53933], radius: 0.05, on: x1}
      l10: {at: [0.065, -0.11883, 2.859], radius: 0.05, on: x1}
      m1: {at: [0.065, 0.0, 0.05889], radius: 0.05, on: x1}
      m2: {at: [0.065, 0.0, 0.381], radius: 0.05, on: x1}
      m3: {at: [0.065, 0.0, 0.661], radius: 0.05, on: x1}
      m4: {at: [0.065, 0.0, 0.941], radius: 0.05, on: x1}
      m5: {at: [0.065, 0.0, 1.221], radius: 0.05, on: x1}
      m6: {at: [0.065, 0.0, 1.501], radius: 0.05, on: x1}
      m7: {at: [0.065, 0.0, 1.900], radius: 0.05, on: x1}
      m8: {at: [0.065, 0.0, 2.21867], radius: 0.05, on: x1}
      m9: {at: [0.065, 0.0, 2.53933], radius: 0.05, on: x1}
      m10: {at: [0.065, 0.0, 2.859], radius: 0.05, on: x1}
    node_sets:
      rail_right: [r1, r2, r3, r4, r5, r6, r7, r8, r9, r10]
      rail_left: [l1, l2, l3, l4, l5, l6, l7, l8, l9, l10]
  slide:                             # the compound slide
    type: rigid
    mass: 170
    com: [0.135, 0.0, 0.26]
    inertia: [8.64, 5.15, 3.59]
  cantilever:                        # the Y-cantilever: ONE beam, its supports move along it
    type: beam
    start: [0.26317, -1.25, 0.26]
    end: [0.26317, 0.75, 0.26]
    section: cantilever_section
    material: cantilever_composite
    orientation: [-1, 0, 0]          # section 2nd coordinate along -X: wide side at the back
    elements: 20
  head_c:                            # C-axis housing with its torque motor
    type: rigid
    mass: 40
    com: [0.26317, 0.85, 0.26]
    inertia: [0.254, 0.242, 0.254]
  head_b:                            # B-axis fork with its torque motor
    type: rigid
    mass: 25
    com: [0.26317, 0.95, 0.26]
    inertia: [0.130, 0.167, 0.130]
  spindle:                           # motor spindle with the tool (rigid)
    type: rigid
    mass: 20
    com: [0.26317, 1.05, 0.26]
    inertia: [0.168, 0.036, 0.168]

axes:
  X: {direction: [1, 0, 0], min: 0.0, max: 2.0, moves: [adapter, tower]}
  Z: {direction: [0, 0, 1], min: 0.0, max: 2.39, moves: slide, on: tower}
  Y: {direction: [0, 1, 0], min: 0.0, max: 1.0, moves: cantilever, on: slide}
  C: {type: rotary, origin: [0.26317, 0.75, 0.26], direction: [0, 1, 0], min: -180deg,
      max: 180deg, moves: head_c, on: cantilever}
  B: {type: rotary, origin: [0.26317, 0.95, 0.26], direction: [1, 0, 0], min: -90deg,
      max: 90deg, moves: [head_b, spindle], on: head_c}

joints:
  # X: the adapter plate on two rails on the bed, four roller carriages, linear motor
  - name: x_guides
    type: linear_guide
    rail_body: ground
    carriage_body: adapter
    direction: [1, 0, 0]
    normal: [0, 0, 1]
    carriages:
      - {name: x_front_left, at: [0.14, -0.3, -0.08]}
      - {name: x_front_right, at: [0.14, 0.3, -0.08]}
      - {name: x_rear_left, at: [-0.46, -0.3, -0.08]}
      - {name: x_rear_right, at: [-0.46, 0.3, -0.08]}
    law: {type: constant, normal: 1.5e9, lateral: 1.2e9}
  - name: x_motor
    type: linear_motor
    bodies: [ground, adapter]
    at: [-0.16, 0.0, -0.10]
    direction: [1, 0, 0]
    stiffness: 1.6e8
  - {name: tower_foot, type: fixed, bodies: [adapter, tower], at: [-0.16, 0.0, 0.0]}
  # Z: the compound slide on the tower's two rails (node sets of the modal body)
  - name: z_right
    type: linear_guide
    rail_body: tower
    rail_nodes: rail_right
    carriage_body: slide
    direction: [0, 0, 1]
    normal: [1, 0, 0]
    carriages:
      - {name: z_right_low, at: [0.085, 0.11883, 0.06]}
      - {name: z_right_high, at: [0.085, 0.11883, 0.46]}
    law: {type: constant, normal: 4.5e8, lateral: 4.0e8}
  - name: z_left
    type: linear_guide
    rail_body: tower
    rail_nodes: rail_left
    carriage_body: slide
    direction: [0, 0, 1]
    normal: [1, 0, 0]
    carriages:
      - {name: z_left_low, at: [0.085, -0.11883, 0.06]}
      - {name: z_left_high, at: [0.085, -0.11883, 0.46]}
    law: {type: constant, normal: 4.5e8, lateral: 4.0e8}
  - name: z_motor                    # magnets on the tower (y = 0), primary on the slide
    type: linear_motor
    bodies: [tower, slide]
    at: [0.085, 0.0, 0.26]
    direction: [0, 0, 1]
    stiffness: 3.9e7
  # Y: reverse arrangement, carriages on the slide, rails on the cantilever's back face
  - name: y_guides
    type: linear_guide
    rail_body: cantilever
    carriage_body: slide
    direction: [0, 1, 0]
    normal: [-1, 0, 0]
    carriages:
      - {name: y_upper_front, at: [0.185, 0.25, 0.32]}
      - {name: y_upper_rear, at: [0.185, -0.25, 0.32]}
      - {name: y_lower_front, at: [0.185, 0.25, 0.20]}
      - {name: y_lower_rear, at: [0.185, -0.25, 0.20]}
    law: {type: constant, normal: 4.5e8, lateral: 4.0e8}
  - name: y_motor                    # magnets on the cantilever, primary on the slide
    type: linear_motor
    bodies: [cantilever, slide]
    at: [0.185, 0.0, 0.26]
    direction: [0, 1, 0]
    stiffness: 2.2e7
  # the milling head: C (rolling, about the cantilever's axis) carries B (rocking)
  - name: c_bearing
    type: rotary_bearing
    bodies: [cantilever, head_c]
    at: [0.26317, 0.75, 0.26]
    axis: [0, 1, 0]
    axial: 3.0e9
    radial: 1.5e9
    tilt: 1.0e7
    drive: {motor_stiffness: 4.4e4, ratio: 1.0}
  - name: b_bearing
    type: rotary_bearing
    bodies: [head_c, head_b]
    at: [0.26317, 0.95, 0.26]
    axis: [1, 0, 0]
    axial: 1.5e9
    radial: 2.0e9
    tilt: 3.0e7
    drive: {motor_stiffness: 4.9e4, ratio: 1.0}
  - {name: spindle_mount, type: fixed, bodies: [head_b, spindle], at: [0.26317, 1.0, 0.26]}

points:
  cantilever_end: {body: cantilever, at: [0.26317, 0.75, 0.26]}   # paper 001's load point
  tcp: {body: spindle, at: [0.26317, 1.30, 0.26]}                 # the tool's end

# Feed drives of the linear axes, for transient simulation and state-space models (the
# static and modal analyses above do not use them: there each linear motor is its servo
# stiffness). Paper 001 models no drives ("in the next step, models of the drive trains ...
# will be developed"), so the gains are chosen from engineering sense for a direct-drive
# (linear-motor) position loop, the same rule for X and Z:
# - velocity loop kp = m w_v with w_v = 2 pi 10 Hz (63 rad/s), m the axis's moved mass
#   (X 1598 kg, Z 393 kg, Y 223 kg): about half the lowest elastic pole of the plant the X
#   drive sees at the middle of the Y travel (24.6 Hz with the X motor freed, Y = 0.25 m,
#   Z = 1.195 m) and below the 11.5 Hz it falls to at full extension;
# - position gain kv = 30 1/s, half of w_v: on a rigid mass a P-P cascade would then have a
#   damping ratio sqrt(w_v / kv) / 2 = 0.72;
# - integral time ti = 0.05 s, three times the velocity loop's time constant 1 / w_v (16 ms);
#   with it the loop on the rigid 1598 kg has a pole pair at 7.8 Hz, damping 0.48, and a
#   real pole at 15.7 1/s (a longer ti damps the pair more but slows that pole);
# - velocity and acceleration feed-forward 1.0 (the acceleration's with the moved mass);
# - current loop a first-order lag of 0.3 ms (about 500 Hz current-loop bandwidth);
# - force limit the peak force of the motor: X a large primary of 10 kN (6.3 m/s^2 on
#   1.6 t), Z 6 kN (gravity's 3.9 kN plus 5 m/s^2 on 393 kg).
# Encoders at the motors (no separate scale). Y has no drive here: its motor is mounted the
# reverse way (magnets on the moving cantilever, primary on the slide, bodies: [cantilever,
# slide]) and a drive's motor must have its second body (the primary) carried by the axis;
# Y keeps its servo stiffness (2.2e7 N/m) in transient runs. The same rule would give it
# kp = 223 kg x 63 rad/s = 1.4e4 N s/m and a 3 kN limit.
drives:
  X:
    motor: x_motor
    position_gain: 30
    velocity_gain: 1.0e5
    integral_time: 0.05
    velocity_feedforward: 1.0
    acceleration_feedforward: 1.0
    current_lag: 3.0e-4
    force_limit: 1.0e4
  Z:
    motor: z_motor
    position_gain: 30
    velocity_gain: 2.5e4
    integral_time: 0.05
    velocity_feedforward: 1.0
    acceleration_feedforward: 1.0
    current_lag: 3.0e-4
    force_limit: 6.0e3
