"""Control laws: the adaptive dynamical sliding-mode controllers of surge, pitch and yaw
(``adsmc``, eqs 44-55)."""
