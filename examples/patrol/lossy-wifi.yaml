# Lossy Wi-Fi (docs/simulator.md, "Network"): the whole fleet's links lose 10% from 5 s to 60 s
# and 30% from 60 s to 120 s, and r2 is cut off altogether (100%) for 5 s at 70 s. canopy test
# models what Fast DDS does with it: a reliable writer repairs every drop at its next heartbeat,
# so loss is delay, and a robot whose presence beats are all lost for a lease is lost.
events:
  - { at: 5.0, type: network, loss: 10%, for: 55.0 }
  - { at: 60.0, type: network, loss: 30%, for: 60.0 }
  - { at: 70.0, type: network, robot: r2, loss: 100%, for: 5.0 }
