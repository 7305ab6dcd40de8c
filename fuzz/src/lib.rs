//! Shared check for the reader fuzz targets: parsing never panics, and a soup it returns keeps
//! the readers' promises (indices in range, finite coordinates, faces of 3+ vertices, one-line
//! errors).

use delmesh::io::{parse_soup, Format};

/// Parses `data` as `format` and checks the result's invariants (panics are the findings).
pub fn check(data: &[u8], format: Format) {
    match parse_soup(data, format, "fuzz") {
        Ok(soup) => {
            let n = soup.positions.len();
            assert!(soup.positions.iter().flatten().all(|c| c.is_finite()));
            assert_eq!(soup.offsets.first(), Some(&0));
            assert_eq!(*soup.offsets.last().unwrap_or(&0) as usize, soup.indices.len());
            for f in soup.faces() {
                assert!(f.len() >= 3);
                assert!(f.iter().all(|&i| (i as usize) < n));
            }
        }
        Err(e) => {
            let msg = e.to_string();
            assert!(msg.starts_with("fuzz: ") && !msg.contains('\n'), "{msg}");
        }
    }
}
