# exc-teleop input map (docs/TELEOP.md): exc-teleop --map config/teleop/gamepad.yaml
# These are the built-in values (exc-teleop --print-map); every key is optional.
# Lever signs make +x = right and +y = forward (away from the operator): a gamepad's y axes grow
# towards the operator, hence the -1 signs.
pattern: iso        # iso | sae: which stick drives boom and stick (the bucket is the right stick's x)
dead_band: 0.08     # fraction of lever travel read as 0
expo: 0.3           # 0 linear .. 1 cubic: finer control near the centre
speed_scale: 0.5    # start value of the speed scale (+ / - keys, speed buttons)
speed_step: 0.1
keyboard:           # terminal key repeat: a held key is a held lever
  repeat_delay_ms: 700  # a pressed key is held this long, waiting for its first repeat (X: 660 ms)
  repeat_gap_ms: 150    # a repeating key counts as released after this long without a repeat
js:                 # /dev/input/js* (struct js_event): axis and button indices (Xbox-style pad)
  left_x: 0
  left_x_sign: +1
  left_y: 1
  left_y_sign: -1
  right_x: 3
  right_x_sign: +1
  right_y: 4
  right_y_sign: -1
  buttons:          # -1 = none; one function per button (the deadman's button does nothing else)
    deadman: 4      # LB, held
    mode: 3         # Y: joint <-> cartesian
    lock: 2         # X: bucket lock
    enable: 7       # start
    disable: 6      # back
    cancel: 1       # B
    pause: 0        # A: the running dig or grade holds on its path
    resume: 10      # the right stick pressed
    speed_up: 5     # RB
    speed_down: -1
evdev:              # /dev/input/event* (struct input_event): ABS_* and key codes (linux/input-event-codes.h)
  left_x: 0         # ABS_X
  left_x_sign: +1
  left_y: 1         # ABS_Y
  left_y_sign: -1
  right_x: 3        # ABS_RX
  right_x_sign: +1
  right_y: 4        # ABS_RY
  right_y_sign: -1
  buttons:
    deadman: 310    # BTN_TL
    mode: 308       # BTN_WEST
    lock: 307       # BTN_NORTH
    enable: 315     # BTN_START
    disable: 314    # BTN_SELECT
    cancel: 305     # BTN_EAST
    pause: 304      # BTN_SOUTH
    resume: 318     # BTN_THUMBR
    speed_up: 311   # BTN_TR
    speed_down: -1
  abs_min: -32768   # used only when the device cannot say (a FIFO or file of recorded events)
  abs_max: 32767
