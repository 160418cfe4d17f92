seed: 1
duration: 3
components:
  - name: walk
    type: util.random_walk
    params: {rate_hz: -1}
