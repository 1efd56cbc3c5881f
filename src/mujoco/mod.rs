//! Safe layer over MuJoCo 2.2.
