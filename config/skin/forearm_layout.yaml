# Forearm skin of the TRX-Arm replica (paper 000, section II-B): 706 piezoresistive tactels at 5 mm
# pitch under 2 mm EVA foam. Rows advance along the forearm from the elbow (row 0) to the wrist;
# columns run across the ventral surface. The wrist end is chamfered (the forearm tapers): 14 cells
# are cut out there. Read by three microcontrollers, each scanning a block of 15 rows.
name: trx_forearm
pitch_m: 0.005
# Nominal centre of cell (row 0, col 0) in the skin frame [m]: 22.5 mm from the elbow axis.
origin_m: [0.0225, -0.0375]
scan_controllers: 3
mask: |
  ################
  ################
  ################
  ################
  ################
  ################
  ################
  ################
  ################
  ################
  ################
  ################
  ################
  ################
  ################
  ################
  ################
  ################
  ################
  ################
  ################
  ################
  ################
  ################
  ################
  ################
  ################
  ################
  ################
  ################
  ################
  ################
  ################
  ################
  ################
  ################
  ################
  ################
  ################
  ################
  ################
  ################
  .##############.
  ..############..
  ....########....
