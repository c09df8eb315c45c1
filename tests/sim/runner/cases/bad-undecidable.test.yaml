program: ../../../../examples/patrol/patrol.task
duration: 100s
expect:
  - client_fails: { channel: /r3/navigate, after: power_off r3, within: 3s }
  - client_fails: { channel: /r3/navigat, after: 10s, within: 3s }
