seed: 1
duration: 3
duraton: 4
components: []
