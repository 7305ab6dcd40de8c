//! Mesh generators. (Being written: see the soup helper.)
