//! Colours: a palette for curves and one for small counts (the numbers of
//! unstable roots in a stability chart such as the paper's Fig. 1).

/// Eight distinguishable colours for curves (Okabe-Ito, readable by
/// colour-blind readers), in the order [`series_color`] hands them out.
pub const SERIES: [&str; 8] = ["#0072B2", "#D55E00", "#009E73", "#CC79A7", "#E69F00", "#56B4E9", "#000000", "#F0E442"];

/// The `i`-th colour of [`SERIES`], cycling.
pub fn series_color(i: usize) -> String {
    SERIES[i % SERIES.len()].to_string()
}

/// Fill for a region with `count` roots in the right half-plane: a clear
/// green for 0 (the stable regions the paper marks "0"), then greys that
/// darken with the count, saturating at 6.
pub fn count_color(count: usize) -> String {
    const GREYS: [&str; 6] = ["#e8e8e8", "#cfcfcf", "#b0b0b0", "#8f8f8f", "#6e6e6e", "#4d4d4d"];
    match count {
        0 => "#9fd89f".to_string(),
        n => GREYS[(n - 1).min(GREYS.len() - 1)].to_string(),
    }
}

/// Text colour readable on [`count_color`]`(count)`: black on the light
/// fills, white on the dark ones.
pub fn count_text_color(count: usize) -> String {
    if count >= 4 { "#ffffff".into() } else { "#000000".into() }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn luminance(hex: &str) -> f64 {
        let channel = |i: usize| u8::from_str_radix(&hex[i..i + 2], 16).map_or(0.0, f64::from);
        0.2126 * channel(1) + 0.7152 * channel(3) + 0.0722 * channel(5)
    }

    #[test]
    fn plot_count_colors_darken() {
        assert_ne!(count_color(0), count_color(1));
        for n in 1..6 {
            assert!(luminance(&count_color(n + 1)) < luminance(&count_color(n)), "{n}");
        }
        assert_eq!(count_color(6), count_color(60));
        for n in 0..8 {
            let contrast = (luminance(&count_color(n)) - luminance(&count_text_color(n))).abs();
            assert!(contrast > 100.0, "count {n}: contrast {contrast}");
        }
    }
}
