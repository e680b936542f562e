# Static blocks and RVO obstacles: a corridor map for trying the planners on detours.
name: walls
seed: 3
map:
  size: [50.0, 50.0]
  static:
    - {min: [15.0, 0.0], max: [17.0, 30.0]}
    - {min: [32.0, 20.0], max: [34.0, 50.0]}
obstacles:
  motion: rvo
  random: {count: 10, radius: 1.0, speed: 2.0}
vehicle: {start: [4.0, 4.0], goal: [46.0, 46.0]}
autonomy: {planner: local_primitives, gaze: lookahead}
