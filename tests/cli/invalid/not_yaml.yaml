# expect: not valid YAML
vehicle: [1, 2
controller: {type: baseline
