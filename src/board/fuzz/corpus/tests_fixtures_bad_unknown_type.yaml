seed: 1
duration: 10
components:
  - name: walk
    type: util.random_wlak
