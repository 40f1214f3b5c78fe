"""The Crazyflie 2.x: its firmware's controllers built from the user's checkout
(:mod:`rpfc.crazyflie.firmware`)."""
