# a base: chain 72 files deep (thousands overflowed the stack)
base: include/chain/c0.yaml
