seed: 1
duration: -3
components: []
