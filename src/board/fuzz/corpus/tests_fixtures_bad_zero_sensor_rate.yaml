seed: 1
duration: 5
world:
  generator: flat
robot:
  path: {pattern: line, from: [0, 0], to: [10, 0]}
components:
  - name: imu
    type: sim.imu
    params: {rate_hz: 0}
