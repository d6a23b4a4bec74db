%YAML:1.
 a:d
p p-
 