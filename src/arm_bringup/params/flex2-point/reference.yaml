reference:
  ros__parameters:
    Ts: 0.001
    reference: point
    set_point:
    - 1.0471975511965976
    - 1.5707963267948966
    system: flex2
