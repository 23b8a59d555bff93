# a scalar where the top-level mapping is expected
just some text
