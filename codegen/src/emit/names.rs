//! Identifiers of generated code: the robot type name from the model name.

/// `planar_2r_elastic` → `Planar2rElastic`.
pub fn camel_case(snake: &str) -> String {
    snake
        .split('_')
        .filter(|s| !s.is_empty())
        .map(|s| {
            let mut c = s.chars();
            match c.next() {
                Some(f) => f.to_ascii_uppercase().to_string() + c.as_str(),
                None => String::new(),
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    #[test]
    fn camel() {
        assert_eq!(super::camel_case("planar_2r_elastic"), "Planar2rElastic");
        assert_eq!(super::camel_case("ur5"), "Ur5");
        assert_eq!(super::camel_case("planar_4r"), "Planar4r");
    }
}
