//! What the agent hears: the sound bank and library, decoding of user sounds, DSP, noise, the
//! spectrogram and the hearing pipeline that joins them.

pub mod bank;
pub mod decode;
pub mod dsp;
pub mod hearing;
pub mod intensity;
pub mod library;
pub mod noise;
pub mod pack_index;
pub mod spectrogram;
pub mod wav;
