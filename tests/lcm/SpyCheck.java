// lcm-spy's own window, checked from inside its JVM (ctest "lcm_spy_xvfb", test_lcm_spy_xvfb.sh;
// issue 14). Starts lcm.spy.Spy (the class tools/lcm-spy runs) on a display (Xvfb in the test),
// finds the channel table in its window and reads it the way the window shows it: the table
// model's cells (Channel, Type, Num Msgs, Undecodable: lcm/spy/Spy$ChannelTableModel). Spy
// writes "?? <fingerprint>" in the Type column for a channel whose fingerprint matches no type
// on the classpath, and counts a message it cannot decode under Undecodable. So a channel is
// decoded when its row names the expected type, has messages and no undecodable one. When every
// expected channel is, it saves a screenshot of the screen (java.awt.Robot) and exits 0; at the
// timeout it prints the table and exits 1.
//
//   java -cp lcm.jar:jchart2d.jar:<types jar>:<this class> SpyCheck URL READY_FILE SHOT.png
//        TIMEOUT_S CHANNEL=TYPE...
// READY_FILE is created once the window and its table exist (the test then starts the flight).
import java.awt.Component;
import java.awt.Container;
import java.awt.Frame;
import java.awt.Rectangle;
import java.awt.Robot;
import java.awt.Toolkit;
import java.awt.image.BufferedImage;
import java.io.File;
import java.util.LinkedHashMap;
import java.util.Map;
import java.util.concurrent.atomic.AtomicReference;
import javax.imageio.ImageIO;
import javax.swing.JTable;
import javax.swing.SwingUtilities;
import javax.swing.table.TableModel;

public final class SpyCheck {
  private SpyCheck() {}

  private static JTable findTable(Component c) {
    if (c instanceof JTable) {
      JTable t = (JTable) c;
      if (column(t.getModel(), "Channel") >= 0 && column(t.getModel(), "Type") >= 0) return t;
    }
    if (c instanceof Container) {
      for (Component child : ((Container) c).getComponents()) {
        JTable t = findTable(child);
        if (t != null) return t;
      }
    }
    return null;
  }

  private static int column(TableModel m, String name) {
    for (int i = 0; i < m.getColumnCount(); ++i) {
      if (name.equals(m.getColumnName(i))) return i;
    }
    return -1;
  }

  /** The rows of spy's channel table: channel -> {type, messages, undecodable}. */
  private static Map<String, String[]> rows() throws Exception {
    AtomicReference<Map<String, String[]>> out = new AtomicReference<>();
    SwingUtilities.invokeAndWait(() -> {
      JTable table = null;
      for (Frame f : Frame.getFrames()) {
        table = findTable(f);
        if (table != null) break;
      }
      if (table == null) return;
      TableModel m = table.getModel();
      int ch = column(m, "Channel"), ty = column(m, "Type"), n = column(m, "Num Msgs"),
          bad = column(m, "Undecodable");
      Map<String, String[]> r = new LinkedHashMap<>();
      for (int i = 0; i < m.getRowCount(); ++i) {
        r.put(String.valueOf(m.getValueAt(i, ch)).trim(),
              new String[] {String.valueOf(m.getValueAt(i, ty)).trim(),
                            n < 0 ? "?" : String.valueOf(m.getValueAt(i, n)).trim(),
                            bad < 0 ? "?" : String.valueOf(m.getValueAt(i, bad)).trim()});
      }
      out.set(r);
    });
    return out.get();
  }

  private static long number(String s) {
    try {
      return Long.parseLong(s.trim());
    } catch (NumberFormatException e) {
      return -1;
    }
  }

  public static void main(String[] args) throws Exception {
    if (args.length < 5) {
      System.err.println("usage: SpyCheck URL READY_FILE SHOT.png TIMEOUT_S CHANNEL=TYPE...");
      System.exit(2);
    }
    final String url = args[0];
    final File ready = new File(args[1]);
    final File shot = new File(args[2]);
    final long deadline = System.currentTimeMillis() + (long) (Double.parseDouble(args[3]) * 1000);
    Map<String, String> want = new LinkedHashMap<>();
    for (int i = 4; i < args.length; ++i) {
      String[] kv = args[i].split("=", 2);
      want.put(kv[0], kv[1]);
    }
    lcm.spy.Spy.main(new String[] {"--lcm-url=" + url});
    Map<String, String[]> seen = null;
    boolean announced = false;
    while (System.currentTimeMillis() < deadline) {
      seen = rows();
      if (seen != null && !announced) {
        if (!ready.createNewFile() && !ready.exists()) throw new IllegalStateException("ready file");
        System.out.println("lcm-spy's window is up, its channel table found");
        announced = true;
      }
      boolean all = seen != null;
      for (Map.Entry<String, String> w : want.entrySet()) {
        String[] r = all ? seen.get(w.getKey()) : null;
        all = r != null && r[0].equals(w.getValue()) && number(r[1]) > 0 && number(r[2]) == 0;
        if (!all) break;
      }
      if (all) {
        Thread.sleep(1500);  // let the counters and the window settle for the screenshot
        seen = rows();
        Rectangle area = new Rectangle(Toolkit.getDefaultToolkit().getScreenSize());
        for (Frame f : Frame.getFrames()) {  // spy's window only, where it is on the screen
          if (f.isShowing() && findTable(f) != null) area = area.intersection(f.getBounds());
        }
        BufferedImage image = new Robot().createScreenCapture(area);
        ImageIO.write(image, "png", shot);
        for (Map.Entry<String, String[]> e : seen.entrySet()) {
          System.out.printf("ok   %-16s type %-12s %8s messages, %s undecodable%n", e.getKey(),
                            e.getValue()[0], e.getValue()[1], e.getValue()[2]);
        }
        System.out.println("PASS: every channel decoded in lcm-spy's window; screenshot " + shot);
        System.exit(0);
      }
      Thread.sleep(250);
    }
    System.out.println("FAIL: not every channel decoded within the timeout; spy's table:");
    if (seen == null) {
      System.out.println("  (no window with a channel table)");
    } else {
      for (Map.Entry<String, String[]> e : seen.entrySet()) {
        System.out.printf("  %-16s type %-24s %8s messages, %s undecodable%n", e.getKey(),
                          e.getValue()[0], e.getValue()[1], e.getValue()[2]);
      }
    }
    System.out.println("  wanted: " + want);
    System.exit(1);
  }
}
