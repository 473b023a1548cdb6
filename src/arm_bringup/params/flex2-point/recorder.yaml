recorder:
  ros__parameters:
    bag: bags/flex2-point
