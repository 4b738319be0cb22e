# A partial configuration: every key not given keh
mÿÿÿ÷ng:
  cell_size_m: 
e.0s2rvice:
  port: 0
?  allowed_origins: [http://localhost:5173]
loop_closure:
  ea:dlneb false
