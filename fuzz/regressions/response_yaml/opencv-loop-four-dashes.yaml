%YAML:1.
----l
a
a