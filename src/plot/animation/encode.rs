//! The GIF encoding: one palette for every frame, each frame after the first the rectangle
//! of the pixels that changed (the rest transparent), frames drawn in parallel.

use super::*;

/// Palette indices of frames drawn over one background: a pixel equal to the
/// background's takes the background's index; the others are looked up with NeuQuant.
/// Pure (the result depends on the pixels alone), so frames can be indexed in parallel.
pub(super) struct Indexer {
    nq: NeuQuant,
    bg: Vec<u8>,
    bg_idx: Vec<u8>,
}

impl Indexer {
    fn new(nq: NeuQuant, bg: Vec<u8>) -> Indexer {
        let mut cache = HashMap::new();
        let bg_idx = bg
            .chunks_exact(3)
            .map(|p| Self::lookup(&nq, &mut cache, p))
            .collect();
        Indexer { nq, bg, bg_idx }
    }

    fn lookup(nq: &NeuQuant, cache: &mut HashMap<[u8; 3], u8>, p: &[u8]) -> u8 {
        *cache
            .entry([p[0], p[1], p[2]])
            .or_insert_with(|| nq.index_of(&[p[0], p[1], p[2], 255]) as u8)
    }

    fn indices(&self, frame: &[u8]) -> Vec<u8> {
        let mut cache = HashMap::new();
        let mut out = self.bg_idx.clone();
        // Byte-wise comparison of the three channels (a slice `==` calls memcmp per pixel).
        for (k, (p, b)) in frame
            .chunks_exact(3)
            .zip(self.bg.chunks_exact(3))
            .enumerate()
        {
            if p[0] != b[0] || p[1] != b[1] || p[2] != b[2] {
                out[k] = Self::lookup(&self.nq, &mut cache, p);
            }
        }
        out
    }
}

/// Frames drawn, indexed and LZW-compressed in parallel per batch (bounded memory: a
/// batch of index buffers at a time); the encoder writes them in order.
pub(super) const BATCH: usize = 16;

/// The GIF of `scene` (see the module docs), titled `title`, as bytes.
///
/// Frames are drawn, indexed and compressed on rayon's pool; each depends on its sample
/// alone and they are written in frame order, so the bytes do not depend on the thread
/// count.
pub fn gif(scene: &Scene, title: &str) -> Result<Vec<u8>> {
    let lay = Layout::new(scene);
    let bg = render_background(scene, &lay, title)?;
    let frames = frame_samples(scene.samples.len());
    // Palette from the background and three frames; pixels that differ from the
    // background (the arm, the cursor) weighted 4× so their colours get entries.
    let mut rgba = Vec::new();
    let push = |rgba: &mut Vec<u8>, p: &[u8]| rgba.extend_from_slice(&[p[0], p[1], p[2], 255]);
    for p in bg.chunks_exact(3) {
        push(&mut rgba, p);
    }
    let picks: Vec<usize> = [0, frames.len() / 2, frames.len().saturating_sub(1)]
        .iter()
        .filter_map(|&f| frames.get(f).copied())
        .collect();
    let sampled = picks
        .par_iter()
        .map(|&i| render_on(&bg, scene, &lay, i))
        .collect::<Result<Vec<_>>>()?;
    for fr in &sampled {
        for (p, q) in fr.chunks_exact(3).zip(bg.chunks_exact(3)) {
            if p != q {
                for _ in 0..4 {
                    push(&mut rgba, p);
                }
            }
        }
    }
    drop(sampled);
    let nq = NeuQuant::new(10, 255, &rgba);
    drop(rgba);
    let mut palette = nq.color_map_rgb();
    palette.resize(256 * 3, 0);
    let indexer = Indexer::new(nq, bg);
    let (w, h) = (SIZE.0 as u16, SIZE.1 as u16);
    let mut out = Vec::new();
    {
        let mut enc = gif::Encoder::new(&mut out, w, h, &palette).map_err(err)?;
        enc.set_repeat(gif::Repeat::Infinite).map_err(err)?;
        // Frame f's rectangle is against frame f − 1: the last index buffer of a batch is
        // kept for the next.
        let mut prev: Option<Vec<u8>> = None;
        for start in (0..frames.len()).step_by(BATCH) {
            let end = (start + BATCH).min(frames.len());
            let idx = frames[start..end]
                .par_iter()
                .map(|&i| Ok(indexer.indices(&render_on(&indexer.bg, scene, &lay, i)?)))
                .collect::<Result<Vec<_>>>()?;
            let encoded: Vec<gif::Frame<'static>> = (start..end)
                .into_par_iter()
                .map(|f| {
                    let cur = &idx[f - start];
                    let delay = if f + 1 == frames.len() {
                        LAST_FRAME_DELAY_CS
                    } else {
                        FRAME_DELAY_CS
                    };
                    let before = if f == start {
                        prev.as_deref()
                    } else {
                        Some(idx[f - start - 1].as_slice())
                    };
                    let mut frame = match before {
                        None => gif::Frame {
                            width: w,
                            height: h,
                            delay,
                            buffer: std::borrow::Cow::Owned(cur.clone()),
                            ..gif::Frame::default()
                        },
                        Some(p) => changed_rect(p, cur, w as usize, h as usize, delay),
                    };
                    frame.make_lzw_pre_encoded();
                    frame
                })
                .collect();
            for frame in &encoded {
                enc.write_lzw_pre_encoded_frame(frame).map_err(err)?;
            }
            prev = idx.into_iter().last();
        }
    }
    Ok(out)
}

/// The index of the transparent colour (the palette has 255 colours).
pub(super) const TRANSPARENT: u8 = 255;

/// The rectangle of the pixels that changed from `prev` to `cur`, the rest transparent.
pub(super) fn changed_rect(
    prev: &[u8],
    cur: &[u8],
    w: usize,
    h: usize,
    delay: u16,
) -> gif::Frame<'static> {
    let (mut x0, mut y0, mut x1, mut y1) = (w, h, 0usize, 0usize);
    for y in 0..h {
        for x in 0..w {
            if prev[y * w + x] != cur[y * w + x] {
                x0 = x0.min(x);
                x1 = x1.max(x);
                y0 = y0.min(y);
                y1 = y1.max(y);
            }
        }
    }
    if x0 > x1 {
        (x0, y0, x1, y1) = (0, 0, 0, 0);
    }
    let mut buf = Vec::with_capacity((x1 - x0 + 1) * (y1 - y0 + 1));
    for y in y0..=y1 {
        for x in x0..=x1 {
            let k = y * w + x;
            buf.push(if prev[k] == cur[k] {
                TRANSPARENT
            } else {
                cur[k]
            });
        }
    }
    gif::Frame {
        left: x0 as u16,
        top: y0 as u16,
        width: (x1 - x0 + 1) as u16,
        height: (y1 - y0 + 1) as u16,
        delay,
        transparent: Some(TRANSPARENT),
        dispose: gif::DisposalMethod::Keep,
        buffer: std::borrow::Cow::Owned(buf),
        ..gif::Frame::default()
    }
}
