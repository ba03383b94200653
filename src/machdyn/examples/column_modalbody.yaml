# A vertical axis on a cast column: the column is a solid finite-element model (a hollow
# tube meshed by gmsh at first use and reduced by Craig-Bampton with inertia corrections,
# 40 fixed-interface modes: its lowest twelve coupled frequencies lie within 1e-6 of the
# unreduced solid's, tests/test_column_full.py; both cached), the slide
# a rigid body on two guide rails on the column's front face, and a ram with the tool
# point on the slide. `machdyn sweep` over Z shows how the frequencies change with the
# slide's height (docs/modal-bodies.md).
#
# Values (not from a paper; a plausible mid-size machining centre):
# - column: grey cast iron (E = 110 GPa, nu = 0.26, 7200 kg/m^3), 0.6 x 0.6 x 2.0 m,
#   walls 40 mm, diaphragms at 0.7 and 1.4 m; clamped at its base (a rigid coupling of the
#   base face to the ground)
# - rails on the front face (y = -0.3 m) at x = -0.2 and +0.2 m, interface points every
#   0.25 m from z = 0.25 to 1.75 m, each tied to the front face within 60 mm
#   (distributing coupling)
# - slide 350 kg on four carriages (two per rail, 0.3 m apart), ram and spindle 250 kg
#   rigidly on the slide; carriage rigidity 1.0e9 N/m normal and lateral (catalogue value
#   of a size-35 roller guide), Z ball screw 40x10 fixed at the column's top
machdyn: 1
name: column with a vertical slide (modal body)
gravity: [0, 0, -9.81]

materials:
  cast_iron: {E: 110.0e9, nu: 0.26, density: 7200}

bodies:
  column:
    type: modal
    mesh: {generate: column, width: 0.6, depth: 0.6, height: 2.0, wall: 0.04,
           element_size: 0.08, order: 2, ribs: [0.7, 1.4]}
    material: cast_iron
    modes: 40
    interfaces:
      base: {at: [0, 0, 0], radius: 1.0, on: base, kind: rigid}
      top: {at: [0, -0.3, 1.95], radius: 0.08, on: y0}
      l1: {at: [-0.2, -0.3, 0.25], radius: 0.06, on: y0}
      l2: {at: [-0.2, -0.3, 0.50], radius: 0.06, on: y0}
      l3: {at: [-0.2, -0.3, 0.75], radius: 0.06, on: y0}
      l4: {at: [-0.2, -0.3, 1.00], radius: 0.06, on: y0}
      l5: {at: [-0.2, -0.3, 1.25], radius: 0.06, on: y0}
      l6: {at: [-0.2, -0.3, 1.50], radius: 0.06, on: y0}
      l7: {at: [-0.2, -0.3, 1.75], radius: 0.06, on: y0}
      r1: {at: [0.2, -0.3, 0.25], radius: 0.06, on: y0}
      r2: {at: [0.2, -0.3, 0.50], radius: 0.06, on: y0}
      r3: {at: [0.2, -0.3, 0.75], radius: 0.06, on: y0}
      r4: {at: [0.2, -0.3, 1.00], radius: 0.06, on: y0}
      r5: {at: [0.2, -0.3, 1.25], radius: 0.06, on: y0}
      r6: {at: [0.2, -0.3, 1.50], radius: 0.06, on: y0}
      r7: {at: [0.2, -0.3, 1.75], radius: 0.06, on: y0}
    node_sets:
      rail_left: [l1, l2, l3, l4, l5, l6, l7]
      rail_right: [r1, r2, r3, r4, r5, r6, r7]
  slide:
    type: rigid
    mass: 350
    com: [0, -0.45, 1.0]
    inertia: [24.0, 18.0, 14.0]
  ram:
    type: rigid
    mass: 250
    com: [0, -0.75, 1.0]
    inertia: [6.0, 4.5, 6.0]

axes:
  Z: {direction: [0, 0, 1], min: -0.55, max: 0.55, moves: [slide, ram]}

joints:
  - {name: foot, type: fixed, bodies: [ground, column], at: [0, 0, 0]}
  - name: z_left
    type: linear_guide
    rail_body: column
    rail_nodes: rail_left
    carriage_body: slide
    direction: [0, 0, 1]
    normal: [0, -1, 0]
    carriages:
      - {name: left_low, at: [-0.2, -0.33, 0.85]}
      - {name: left_high, at: [-0.2, -0.33, 1.15]}
    law: {type: constant, normal: 1.0e9, lateral: 1.0e9}
  - name: z_right
    type: linear_guide
    rail_body: column
    rail_nodes: rail_right
    carriage_body: slide
    direction: [0, 0, 1]
    normal: [0, -1, 0]
    carriages:
      - {name: right_low, at: [0.2, -0.33, 0.85]}
      - {name: right_high, at: [0.2, -0.33, 1.15]}
    law: {type: constant, normal: 1.0e9, lateral: 1.0e9}
  - name: z_screw
    type: ball_screw
    screw_body: column
    nut_body: slide
    direction: [0, 0, 1]
    nut: [0, -0.36, 1.0]
    bearing: [0, -0.36, 1.95]
    shaft: {root_diameter: 0.034, span: 1.9, support: fixed_free,
            nut_stiffness: 8.0e8, bearing_stiffness: 8.0e8}
  - {name: ram_mount, type: fixed, bodies: [slide, ram], at: [0, -0.6, 1.0]}

points:
  tcp: {body: ram, at: [0, -1.0, 1.0]}
