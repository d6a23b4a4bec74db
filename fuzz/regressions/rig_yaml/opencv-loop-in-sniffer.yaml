%YAML:1.0
-----%YAML:1.0
-----
format: hdr4•lpefce:0
format: hdr4•lpefce:0