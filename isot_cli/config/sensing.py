"""The sensors' error models of ``perception.realism: lab`` (``perception.errors``), each with its literature
defaults; sources and the reasoning behind each number: docs/sensing.md. ``scale`` multiplies a model's error
magnitudes (the sensing sweep's knob; 0 turns the model off)."""

from __future__ import annotations

from typing import Annotated

from pydantic import Field, model_validator

from isot_cli.config.validation import StrictModel

Scale = Annotated[float, Field(ge=0, le=10, description="multiplies this model's error magnitudes (0: off) [-]")]


class DepthCameraErrors(StrictModel):
    """What every depth camera's errors declare: lateral noise, the second view's baseline (its shadows) and the
    real sensor's focal length (its noise and quantisation), invalid pixels at depth edges."""

    scale: Scale = 1.0
    lateral_px: float = Field(0.8, ge=0, description="lateral SD at the sensor's resolution [px]")
    focal_px: float = Field(gt=0, description="the real sensor's focal length at its resolution [px]")
    baseline: float = Field(gt=0, description="the baseline to the projector or second imager [m]")
    edge_jump: float = Field(0.02, gt=0, description="pixels next to a depth step larger than this are invalid [m]")


class StructuredLightDepth(DepthCameraErrors):
    """Axial noise of a structured-light camera after Nguyen, Izadi & Lovell 2012 (Kinect): :math:`\\sigma_z =
    a + b\\,(z - z_0)^2` plus the grazing-angle term above 60°; lateral noise; disparity quantisation; holes where
    the projector cannot light the surface; invalid pixels at depth edges."""

    focal_px: float = Field(580.0, gt=0, description="the real sensor's focal length (Kinect) [px]")
    baseline: float = Field(0.075, gt=0, description="projector-to-camera baseline (Kinect) [m]")
    axial_base: float = Field(0.0012, ge=0, description="a: axial SD at z_0 [m]")
    axial_quadratic: float = Field(0.0019, ge=0, description="b: axial SD growth [m per m^2]")
    axial_min_range: float = Field(0.4, ge=0, description="z_0: the range of least axial noise [m]")
    angle_term: float = Field(0.0001, ge=0, description="grazing term c/sqrt(z) theta^2/(pi/2 - theta)^2, c [m^1.5]")
    disparity_step: float = Field(0.125, gt=0, description="disparity quantisation step [px]")


class StereoDepth(DepthCameraErrors):
    """RMS depth error of an active stereo camera (Intel RealSense D400, Grunnet-Jepsen et al. 2018):
    :math:`z^2 s / (f B)`; lateral noise; depth units; holes where the second imager cannot see; edge pixels."""

    focal_px: float = Field(430.0, gt=0, description="f: the real sensor's focal length (D435, 848 x 480) [px]")
    baseline: float = Field(0.05, gt=0, description="B: the imagers' baseline (D435) [m]")
    subpixel: float = Field(0.08, gt=0, description="s: subpixel RMS of the stereo match [px]")
    depth_unit: float = Field(0.001, gt=0, description="the depth image's unit (D400 default depth scale) [m]")


class DepthErrors(StrictModel):
    """One depth model per camera: the fixed tracking camera a structured-light one (Kinect class), the eye-in-hand
    detection camera an active-stereo one (RealSense D400 class)."""

    tracking: StructuredLightDepth = StructuredLightDepth()
    detection: StereoDepth = StereoDepth()


class KeypointErrors(StrictModel):
    """A 2-D keypoint detector's errors after PoseFix (Moon et al. 2019) in the classes of Ronchi & Perona 2017, each
    keypoint's displacement scaled by the person's size and the keypoint's COCO sigma; an error persists over
    frames as a tracker's does."""

    scale: Scale = 1.0
    jitter: float = Field(0.15, ge=0, le=1, description="share of keypoints with 0.5 <= OKS < 0.85 [-]")
    miss: float = Field(0.05, ge=0, le=1, description="share with OKS < 0.5 away from any body part [-]")
    inversion: float = Field(0.03, ge=0, le=1, description="share swapped with the left/right counterpart [-]")
    persistence: float = Field(
        0.6, ge=0, lt=1, description="chance that a keypoint's error carries over to the next frame [-]"
    )

    @model_validator(mode="after")
    def _rates(self) -> KeypointErrors:
        if self.jitter + self.miss + self.inversion > 1:
            raise ValueError("jitter + miss + inversion must not exceed 1")
        return self


class TaxelErrors(StrictModel):
    """Each skin taxel a piezoresistive element read through a voltage divider and an ADC, with hysteresis, noise,
    slow drift and crosstalk; the pipeline decodes it with the nominal divider curve."""

    scale: Scale = 1.0
    compression_scale: float = Field(
        0.001, gt=0, description="d_0: the element's conductance grows as 1 + d / d_0 with its compression d [m]"
    )
    divider_ratio: float = Field(1.0, gt=0, description="R_ref / R_0 of the divider [-]")
    adc_bits: int = Field(10, ge=6, le=16, description="the ADC's resolution [bit]")
    noise_lsb: float = Field(0.5, ge=0, description="SD of the read-out noise [LSB]")
    drift_lsb: float = Field(0.2, ge=0, description="offset random walk since the trial's tare [LSB / sqrt(s)]")
    hysteresis: float = Field(
        0.00001, ge=0, description="width of the loading/unloading gap (play operator) in compression [m]"
    )
    crosstalk: float = Field(0.05, ge=0, le=0.5, description="share of each neighbour's signal a taxel reads [-]")
    tare_samples: int = Field(100, ge=1, description="readings averaged by the tare at rest [-]")


class PoseError(StrictModel):
    """An error of a camera's calibrated pose: drawn once per trial, per axis, in the camera frame."""

    translation: float = Field(ge=0, description="RMS length of the translation error [m]")
    rotation: float = Field(ge=0, description="RMS angle of the rotation error [deg]")


class CalibrationErrors(StrictModel):
    """The calibrations Eq. 11 and Eq. 41 rely on."""

    scale: Scale = 1.0
    hand_eye: PoseError = PoseError(translation=0.0011, rotation=0.66)
    tracking_extrinsic: PoseError = PoseError(translation=0.003, rotation=0.5)


class SensorErrors(StrictModel):
    """The error models of ``realism: lab``."""

    depth: DepthErrors = DepthErrors()
    keypoints: KeypointErrors = KeypointErrors()
    tactile: TaxelErrors = TaxelErrors()
    calibration: CalibrationErrors = CalibrationErrors()
