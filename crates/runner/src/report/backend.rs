//! One drawing backend over plotters' bitmap and SVG backends, so every
//! figure's drawing code (and plotters' generic chart code under it) is
//! instantiated once, not once per output format.
//!
//! [`Backend`] forwards every method of [`DrawingBackend`], those with
//! default implementations too, to the backend it wraps: each keeps its own
//! overrides (the SVG backend writes text, paths and circles as elements,
//! the bitmap backend rasterizes them), so the files are the same as when
//! the figures drew on the two backends directly.

use plotters::prelude::*;
use plotters_backend::{
    BackendColor, BackendCoord, BackendStyle, BackendTextStyle, DrawingErrorKind,
};
use std::error::Error;

/// The bitmap backend's error type.
type BitmapError = <BitMapBackend<'static> as DrawingBackend>::ErrorType;

/// The SVG backend's error type.
type SvgError = <SVGBackend<'static> as DrawingBackend>::ErrorType;

/// An error of the backend a [`Backend`] wraps; its message is that
/// backend's own.
#[derive(Debug, thiserror::Error)]
pub(crate) enum BackendError {
    /// The bitmap backend's error.
    #[error(transparent)]
    Bitmap(BitmapError),
    /// The SVG backend's error.
    #[error(transparent)]
    Svg(SvgError),
}

/// The PNG (bitmap) or the SVG backend, drawn on through one type.
pub(crate) enum Backend<'a> {
    /// RGB pixels into a caller's buffer.
    Bitmap(BitMapBackend<'a>),
    /// SVG text into a caller's string.
    Svg(SVGBackend<'a>),
}

/// An inner backend's error as the [`Backend`]'s, `wrap` saying which.
fn lift<E: Error + Send + Sync>(
    e: DrawingErrorKind<E>,
    wrap: fn(E) -> BackendError,
) -> DrawingErrorKind<BackendError> {
    match e {
        DrawingErrorKind::DrawingError(e) => DrawingErrorKind::DrawingError(wrap(e)),
        DrawingErrorKind::FontError(e) => DrawingErrorKind::FontError(e),
    }
}

/// Call `$call` on the wrapped backend, bound to `$b`, and lift its error.
macro_rules! forward {
    ($self:ident, $b:ident => $call:expr) => {
        match $self {
            Backend::Bitmap($b) => $call.map_err(|e| lift(e, BackendError::Bitmap)),
            Backend::Svg($b) => $call.map_err(|e| lift(e, BackendError::Svg)),
        }
    };
}

/// Every method, those with default implementations too, is the wrapped
/// backend's own.
impl DrawingBackend for Backend<'_> {
    type ErrorType = BackendError;

    fn get_size(&self) -> (u32, u32) {
        match self {
            Backend::Bitmap(b) => b.get_size(),
            Backend::Svg(b) => b.get_size(),
        }
    }

    fn ensure_prepared(&mut self) -> Result<(), DrawingErrorKind<BackendError>> {
        forward!(self, b => b.ensure_prepared())
    }

    fn present(&mut self) -> Result<(), DrawingErrorKind<BackendError>> {
        forward!(self, b => b.present())
    }

    fn draw_pixel(
        &mut self,
        point: BackendCoord,
        color: BackendColor,
    ) -> Result<(), DrawingErrorKind<BackendError>> {
        forward!(self, b => b.draw_pixel(point, color))
    }

    fn draw_line<S: BackendStyle>(
        &mut self,
        from: BackendCoord,
        to: BackendCoord,
        style: &S,
    ) -> Result<(), DrawingErrorKind<BackendError>> {
        forward!(self, b => b.draw_line(from, to, style))
    }

    fn draw_rect<S: BackendStyle>(
        &mut self,
        upper_left: BackendCoord,
        bottom_right: BackendCoord,
        style: &S,
        fill: bool,
    ) -> Result<(), DrawingErrorKind<BackendError>> {
        forward!(self, b => b.draw_rect(upper_left, bottom_right, style, fill))
    }

    fn draw_path<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        path: I,
        style: &S,
    ) -> Result<(), DrawingErrorKind<BackendError>> {
        forward!(self, b => b.draw_path(path, style))
    }

    fn draw_circle<S: BackendStyle>(
        &mut self,
        center: BackendCoord,
        radius: u32,
        style: &S,
        fill: bool,
    ) -> Result<(), DrawingErrorKind<BackendError>> {
        forward!(self, b => b.draw_circle(center, radius, style, fill))
    }

    fn fill_polygon<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        vert: I,
        style: &S,
    ) -> Result<(), DrawingErrorKind<BackendError>> {
        forward!(self, b => b.fill_polygon(vert, style))
    }

    fn draw_text<TStyle: BackendTextStyle>(
        &mut self,
        text: &str,
        style: &TStyle,
        pos: BackendCoord,
    ) -> Result<(), DrawingErrorKind<BackendError>> {
        forward!(self, b => b.draw_text(text, style, pos))
    }

    fn estimate_text_size<TStyle: BackendTextStyle>(
        &self,
        text: &str,
        style: &TStyle,
    ) -> Result<(u32, u32), DrawingErrorKind<BackendError>> {
        forward!(self, b => b.estimate_text_size(text, style))
    }

    fn blit_bitmap(
        &mut self,
        pos: BackendCoord,
        size: (u32, u32),
        src: &[u8],
    ) -> Result<(), DrawingErrorKind<BackendError>> {
        forward!(self, b => b.blit_bitmap(pos, size, src))
    }
}
