# expect: expected a mapping of sections
- vehicle
- controller
