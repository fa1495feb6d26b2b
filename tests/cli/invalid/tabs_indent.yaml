# expect: not valid YAML
vehicle:
	mass: 1.0
