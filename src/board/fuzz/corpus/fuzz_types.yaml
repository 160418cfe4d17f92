seed: 3
duration: 5
components:
  - {name: src, type: util.constant, params: {value: 1, rate_hz: 5}}
  - name: m
    type: fuzz.mount
    params: {parent: base_link, child: cam, xyz_m: [0.1, 0, 0.5]}
  - name: x
    type: fuzz.multi
    params: &p {x: 2.5, flag: true, count: 7, mode: slow, gains: [1, 2]}
  - {name: y, type: fuzz.multi, params: *p}
  - {name: g, type: util.gain}
connections:
  - src.out -> m.in
  - m.pos -> x.v
  - m.event -> x.e
  - x.out -> g.in
  - x.pose_out -> y.pose
  - g.out -> y.a
schedule:
  - {at: 1, set: {g.gain: 2, x.mode: fast}}
  - at: 2.5
    set: {x.x: -1, x.flag: false}
#set x.count=9
#set g.gain=0.5
