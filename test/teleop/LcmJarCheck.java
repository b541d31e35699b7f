// teleop.lcm_java_jar: the jar lcm-spy loads (build/src/lcm/exc_lcm_types.jar) decodes the C++
// side's bytes, and each class's fingerprint (what lcm-spy matches a channel's messages by) is the
// C++ one. usage: java -cp lcm.jar:exc_lcm_types.jar:. LcmJarCheck STATE_BYTES_FILE < HASHES
import java.io.BufferedReader;
import java.io.DataInputStream;
import java.io.FileInputStream;
import java.io.InputStreamReader;

public class LcmJarCheck {
  public static void main(String[] args) throws Exception {
    exc.arm_state_t m = new exc.arm_state_t(new DataInputStream(new FileInputStream(args[0])));
    if (m.tip_x != 6.4 || !m.fault_text.equals("jar check")) {
      System.out.println("FAIL: decoded tip_x " + m.tip_x + ", fault_text '" + m.fault_text + "'");
      System.exit(1);
    }
    BufferedReader in = new BufferedReader(new InputStreamReader(System.in));
    int checked = 0;
    for (String line; (line = in.readLine()) != null; ) {
      String[] w = line.split(" ");
      long want = Long.parseLong(w[1]);
      long got = Class.forName(w[0]).getField("LCM_FINGERPRINT").getLong(null);
      if (got != want) {
        System.out.println("FAIL: " + w[0] + " fingerprint " + got + ", C++ " + want);
        System.exit(1);
      }
      ++checked;
    }
    System.out.println("PASS: arm_state_t decoded, " + checked + " fingerprints equal");
    System.exit(checked == 5 ? 0 : 1);
  }
}
