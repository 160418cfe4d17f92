seed: 1
duration: 10
components:
  - {name: a, type: util.pass}
  - {name: b, type: util.pass}
  - {name: c, type: util.sum}
connections:
  - a.out -> b.in
  - b.out -> c.a
  - c.out -> a.in
schedule:
  - at: &t 1
    set: {c.x: [&l [1, 2], *l]}
