//! Mesh metrics. (Being written: see the metrics helper.)
