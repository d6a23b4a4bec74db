%YAML:1.0
   -  []
-
<?AML