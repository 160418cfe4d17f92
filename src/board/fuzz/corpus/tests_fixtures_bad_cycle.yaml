seed: 1
duration: 3
components:
  - name: g1
    type: util.gain
  - name: g2
    type: util.gain
connections:
  - g1.out -> g2.in
  - g2.out -> g1.in
