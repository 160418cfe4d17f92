seed: 1
duration: 10
components:
  - name: a
    type: [util.constant
