use std::time::Instant;
fn main() {
    for f in std::env::args().skip(1) {
        let dec = png::Decoder::new(std::fs::File::open(&f).unwrap());
        let mut r = dec.read_info().unwrap();
        let mut buf = vec![0; r.output_buffer_size()];
        let info = r.next_frame(&mut buf).unwrap();
        let rgb = &buf[..info.buffer_size()];
        for (cname, c) in [
            ("fast", png::Compression::Fast),
            ("default", png::Compression::Default),
            ("best", png::Compression::Best),
        ] {
            for (fname, filt, ad) in [
                ("adaptive", png::FilterType::Sub, true),
                ("sub", png::FilterType::Sub, false),
                ("up", png::FilterType::Up, false),
                ("paeth", png::FilterType::Paeth, false),
                ("none", png::FilterType::NoFilter, false),
            ] {
                let t = Instant::now();
                let mut out = Vec::new();
                {
                    let mut enc = png::Encoder::new(&mut out, info.width, info.height);
                    enc.set_color(png::ColorType::Rgb);
                    enc.set_depth(png::BitDepth::Eight);
                    enc.set_compression(c);
                    enc.set_filter(filt);
                    enc.set_adaptive_filter(if ad {
                        png::AdaptiveFilterType::Adaptive
                    } else {
                        png::AdaptiveFilterType::NonAdaptive
                    });
                    let mut w = enc.write_header().unwrap();
                    w.write_image_data(rgb).unwrap();
                }
                println!(
                    "{f} {cname} {fname}: {:.1} ms {} B",
                    t.elapsed().as_secs_f64() * 1e3,
                    out.len()
                );
            }
        }
    }
}
