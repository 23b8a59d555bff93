# base names a directory
base: include
