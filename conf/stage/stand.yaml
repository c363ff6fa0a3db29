name: stand
task: CEER/G1Stand-v0
