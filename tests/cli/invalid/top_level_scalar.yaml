# expect: expected a mapping of sections
just some text
