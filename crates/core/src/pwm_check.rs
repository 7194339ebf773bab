//! PWM check (being written).
