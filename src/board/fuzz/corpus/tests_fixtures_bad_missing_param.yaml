seed: 1
duration: 3
components:
  - name: stop
    type: util.stop_when
