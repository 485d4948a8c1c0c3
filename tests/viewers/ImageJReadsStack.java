import ij.ImagePlus;
import ij.io.Opener;
import ij.measure.Calibration;

public class ImageJReadsStack {
  public static void main(String[] args) {
    ImagePlus imp = new Opener().openImage(args[0]);
    Calibration c = imp.getCalibration();
    imp.setPosition(1, 1, 3);
    System.out.println("frames=" + imp.getNFrames() + " slices=" + imp.getNSlices() + " width="
        + imp.getWidth() + " height=" + imp.getHeight() + " interval=" + c.frameInterval + " unit="
        + c.getUnit() + " pixel=" + c.pixelWidth + " mean3=" + imp.getProcessor().getStatistics().mean);
  }
}
