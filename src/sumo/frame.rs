//! SUMO's frame <-> the project's frame. The only place these conversions live.
//!
//! SUMO: a vehicle's position is its front bumper, its angle is degrees
//! clockwise from north (+y). Here: the centre of the bounding box, and
//! radians counter-clockwise from +x.

use crate::math;

/// SUMO angle (degrees clockwise from north) -> heading (radians CCW from +x), in (-pi, pi].
pub fn heading_from_sumo_angle(angle_deg: f64) -> f64 {
    crate::angle::wrap_angle((90.0 - angle_deg).to_radians())
}

/// Heading (radians CCW from +x) -> SUMO angle (degrees clockwise from north), in [0, 360).
pub fn sumo_angle_from_heading(heading: f64) -> f64 {
    (90.0 - heading.to_degrees()).rem_euclid(360.0)
}

/// Box centre from SUMO's front-bumper position.
pub fn centre_from_front(x: f64, y: f64, heading: f64, length: f64) -> (f64, f64) {
    (x - 0.5 * length * math::cos(heading), y - 0.5 * length * math::sin(heading))
}

/// SUMO's front-bumper position from the box centre.
pub fn front_from_centre(x: f64, y: f64, heading: f64, length: f64) -> (f64, f64) {
    (x + 0.5 * length * math::cos(heading), y + 0.5 * length * math::sin(heading))
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn north_is_plus_y_and_east_is_plus_x() {
        assert!((heading_from_sumo_angle(0.0) - PI / 2.0).abs() < 1e-12);
        assert!(heading_from_sumo_angle(90.0).abs() < 1e-12);
        assert!((heading_from_sumo_angle(180.0) + PI / 2.0).abs() < 1e-12);
        for a in [0.0, 10.0, 95.0, 181.0, 359.0] {
            assert!((sumo_angle_from_heading(heading_from_sumo_angle(a)) - a).abs() < 1e-9);
        }
    }

    #[test]
    fn centre_is_half_a_length_behind_the_front() {
        let (cx, cy) = centre_from_front(10.0, 5.0, 0.0, 4.0);
        assert_eq!((cx, cy), (8.0, 5.0));
        let (fx, fy) = front_from_centre(cx, cy, 0.0, 4.0);
        assert_eq!((fx, fy), (10.0, 5.0));
    }
}
